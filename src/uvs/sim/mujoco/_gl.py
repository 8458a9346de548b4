"""Pick an offscreen OpenGL backend for MuJoCo before ``mujoco`` is imported.

MuJoCo reads ``MUJOCO_GL`` once, at import. When it is unset we choose EGL if a vendor library
is installed (Mesa's ``libegl-mesa0`` on Debian), else OSMesa (``libosmesa6``); a value set by
the user is kept.
"""

from __future__ import annotations

import ctypes.util
import glob
import os

_EGL_VENDORS = ("/usr/share/glvnd/egl_vendor.d/*.json", "/etc/glvnd/egl_vendor.d/*.json")


def select_backend() -> str | None:
    """Set ``MUJOCO_GL`` if unset and return it (None when no offscreen backend is found)."""
    if "MUJOCO_GL" not in os.environ:
        if ctypes.util.find_library("EGL") and any(glob.glob(p) for p in _EGL_VENDORS):
            os.environ["MUJOCO_GL"] = "egl"
        elif ctypes.util.find_library("OSMesa"):
            os.environ["MUJOCO_GL"] = "osmesa"
    return os.environ.get("MUJOCO_GL")


def render_problem() -> str | None:
    """Why offscreen rendering does not work here, or None when it does (creates a context)."""
    import mujoco

    try:
        context = mujoco.GLContext(8, 8)
        context.make_current()
        context.free()
    except Exception as exc:  # any backend failure means: no rendering here
        return f"no offscreen OpenGL (MUJOCO_GL={os.environ.get('MUJOCO_GL')}): {exc}"
    return None
