"""The MuJoCo world: WAM dynamics, a libbarrett-like controller, rendered RGB-D cameras.

Importing this package picks an offscreen OpenGL backend (``MUJOCO_GL``) unless one is set.
"""

from uvs.sim.mujoco._gl import select_backend

select_backend()
