"""Start-up time of ``uvs --help`` beside bare Python (``python -c pass``), interleaved.

Run: .venv/bin/python bench/cli_start.py [--runs 21]   (goal: under 0.5 s more than bare Python)
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time
from pathlib import Path

COMMANDS = {
    "python -c pass": [sys.executable, "-c", "pass"],
    "uvs --help": [str(Path(sys.executable).with_name("uvs")), "--help"],
}


def wall_time(argv: list[str]) -> float:
    start = time.perf_counter()
    subprocess.run(argv, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--runs", type=int, default=21)
    runs = parser.parse_args().runs
    times: dict[str, list[float]] = {label: [] for label in COMMANDS}
    for _ in range(runs):  # interleaved, so a change in machine load hits both alike
        for label, argv in COMMANDS.items():
            times[label].append(wall_time(argv))
    medians = {label: statistics.median(t) for label, t in times.items()}
    for label, median in medians.items():
        print(f"{label:<16} median {1000 * median:7.1f} ms over {runs} runs")
    extra = medians["uvs --help"] - medians["python -c pass"]
    print(f"{'difference':<16}        {1000 * extra:7.1f} ms (goal < 500 ms)")


if __name__ == "__main__":
    main()
