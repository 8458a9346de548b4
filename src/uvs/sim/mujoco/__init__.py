"""The MuJoCo world: WAM dynamics, a libbarrett-like controller, rendered RGB-D cameras.

Import MuJoCo from here (``from uvs.sim.mujoco import mujoco``): this package picks an offscreen
OpenGL backend (``MUJOCO_GL``) unless one is set, before ``mujoco`` is imported, and binds the
backend's context even when ``mujoco`` was imported earlier (:mod:`uvs.sim.mujoco._gl`).
"""

from uvs.sim.mujoco._gl import bind_context, select_backend

select_backend()

import mujoco  # noqa: E402  (after MUJOCO_GL is set)

bind_context(mujoco)

__all__ = ["mujoco"]
