"""Wall time of the README's main job (``uvs demo``, headless), beside the geometric demo.

Run: .venv/bin/python bench/demo_time.py [--runs 1]
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def timed(*args: str) -> float:
    uvs = Path(sys.executable).with_name("uvs")
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        subprocess.run(
            [str(uvs), "demo", "--headless", "--out", out, *args], check=True, capture_output=True
        )
        return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--runs", type=int, default=1)
    runs = parser.parse_args().runs
    for label, args in (
        ("uvs demo (mujoco, rendered, tracked)", ()),
        ("uvs demo --world geometric", ("--world", "geometric")),
    ):
        times = [timed(*args) for _ in range(runs)]
        print(f"{label:<40} median {statistics.median(times):6.1f} s over {runs} run(s)")


if __name__ == "__main__":
    main()
