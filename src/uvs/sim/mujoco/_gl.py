"""Pick an offscreen OpenGL backend for MuJoCo, whatever imported ``mujoco`` first.

MuJoCo reads ``MUJOCO_GL`` once, at import, and binds ``mujoco.GLContext`` to that backend.
When it is unset we choose EGL if a vendor library is installed (Mesa's ``libegl-mesa0`` on
Debian), else OSMesa (``libosmesa6``); a value set by the user is kept. A script or test that ran
``import mujoco`` before uvs got GLFW, which needs a display: :func:`bind_context` then binds
``mujoco.GLContext`` to the chosen backend, so uvs renders the same whatever the import order.
"""

from __future__ import annotations

import ctypes.util
import glob
import importlib
import os
from types import ModuleType

_EGL_VENDORS = ("/usr/share/glvnd/egl_vendor.d/*.json", "/etc/glvnd/egl_vendor.d/*.json")
_OFFSCREEN = {"egl": "mujoco.egl", "osmesa": "mujoco.osmesa"}  # MUJOCO_GL -> context module


def select_backend() -> str | None:
    """Set ``MUJOCO_GL`` if unset and return it (None when no offscreen backend is found)."""
    if "MUJOCO_GL" not in os.environ:
        if ctypes.util.find_library("EGL") and any(glob.glob(p) for p in _EGL_VENDORS):
            os.environ["MUJOCO_GL"] = "egl"
        elif ctypes.util.find_library("OSMesa"):
            os.environ["MUJOCO_GL"] = "osmesa"
    return os.environ.get("MUJOCO_GL")


def bind_context(mujoco: ModuleType) -> None:
    """Make ``mujoco.GLContext`` the context of the offscreen backend in ``MUJOCO_GL``."""
    name = _OFFSCREEN.get(os.environ.get("MUJOCO_GL", "").lower().strip())
    current = getattr(mujoco, "GLContext", None)
    if name is None or getattr(current, "__module__", None) == name:
        return
    try:
        mujoco.GLContext = importlib.import_module(name).GLContext
    except ImportError:  # e.g. PyOpenGL already set to another platform: render_problem() says
        return


def render_problem() -> str | None:
    """Why offscreen rendering does not work here, or None when it does (creates a context)."""
    from uvs.sim.mujoco import mujoco

    try:
        context = mujoco.GLContext(8, 8)
        context.make_current()
        context.free()
    except Exception as exc:  # any backend failure means: no rendering here
        return f"no offscreen OpenGL (MUJOCO_GL={os.environ.get('MUJOCO_GL')}): {exc}"
    return None
