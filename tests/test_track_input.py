"""``uvs track`` refuses a region it cannot track (exit 2, one line) before it opens anything."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

UVS = str(Path(sys.executable).with_name("uvs"))


@pytest.mark.parametrize(
    ("flag", "value"),
    [
        ("--box", "100,80,-60,-60"),  # a negative size
        ("--box", "100,80,60,0"),  # an empty region
        ("--box", "100,80,nan,60"),
        ("--point", "inf,20"),
        ("--corners", "1,2,3"),
    ],
)
def test_a_region_that_cannot_be_tracked_is_refused(tmp_path: Path, flag: str, value: str) -> None:
    clip = tmp_path / "clip.mp4"  # never opened: the region is checked first
    done = subprocess.run(
        [UVS, "track", str(clip), f"{flag}={value}", "--output", str(tmp_path / "out.mp4")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2 and len(lines) == 1, done.stderr
    assert flag.removeprefix("--") in lines[0] and value in lines[0]
    assert list(tmp_path.iterdir()) == []
