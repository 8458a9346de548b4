"""Offscreen rendering does not depend on who imported ``mujoco`` first (MUJOCO_GL unset)."""

from __future__ import annotations

import os
import subprocess
import sys

from conftest import require

require("mujoco")

# Renders one frame through uvs and prints a digest of it; {first} runs before anything of uvs.
SCRIPT = """
{first}
import hashlib
import numpy as np
from uvs.sim.mujoco.world import MujocoWorld
from uvs.sim.scenes import scene

world = MujocoWorld.build(scene("3dof"), cameras=1, rng=np.random.default_rng(0))
frame = world.camera(world.camera_names[0]).read()
world.close()
print(frame.rgb.shape, round(float(frame.rgb.std()), 3), hashlib.sha1(frame.rgb).hexdigest())
"""


def _render(first: str) -> str:
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "DISPLAY")}
    env.pop("PYOPENGL_PLATFORM", None)
    out = subprocess.run(
        [sys.executable, "-c", SCRIPT.format(first=first)],
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert out.returncode == 0, out.stderr[-2000:]
    return out.stdout


def test_uvs_renders_after_a_bare_import_mujoco() -> None:
    """As a test file or a user's script does: ``import mujoco`` first, then uvs renders."""
    frame = _render("import mujoco")
    assert frame.startswith("(480, 640, 3)") and float(frame.split()[3]) > 1.0  # not blank
    assert frame == _render("")  # the same image as with uvs choosing the backend first
