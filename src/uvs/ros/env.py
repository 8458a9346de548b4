"""Finding Debian's ROS 1 Python packages from a virtual environment."""

from __future__ import annotations

import importlib
import os
import socket
import sys
from types import ModuleType
from urllib.parse import urlparse

DEBIAN_DIST_PACKAGES = "/usr/lib/python3/dist-packages"
INSTALL_HINT = (
    "apt-get install python3-rospy python3-rosmaster python3-genpy python3-std-msgs "
    "python3-sensor-msgs python3-geometry-msgs python3-std-srvs (see scripts/debian-packages.txt)"
)


class RosUnavailable(RuntimeError):
    """ROS 1 is not installed, or its master cannot be reached."""


def import_ros(name: str = "rospy") -> ModuleType:
    """Import a ROS 1 Python module, appending Debian's dist-packages to ``sys.path`` if needed.

    Appended (not prepended), so the environment's own numpy and friends keep precedence.
    """
    try:
        return importlib.import_module(name)
    except ImportError:
        if os.path.isdir(DEBIAN_DIST_PACKAGES) and DEBIAN_DIST_PACKAGES not in sys.path:
            sys.path.append(DEBIAN_DIST_PACKAGES)
        try:
            return importlib.import_module(name)
        except ImportError as exc:
            raise RosUnavailable(
                f"ROS 1 module {name!r} not found ({exc}); {INSTALL_HINT}"
            ) from None


def master_uri() -> str:
    """The master to talk to: ``ROS_MASTER_URI``, by default on loopback."""
    return os.environ.get("ROS_MASTER_URI", "http://127.0.0.1:11311")


def check_master(uri: str | None = None, timeout: float = 3.0) -> None:
    """Raise RosUnavailable within ``timeout`` seconds when nothing listens at the master's port."""
    uri = uri or master_uri()
    parsed = urlparse(uri)
    try:
        with socket.create_connection((parsed.hostname, parsed.port or 11311), timeout=timeout):
            return
    except OSError as exc:
        raise RosUnavailable(
            f"no ROS master at {uri} ({exc.strerror or exc}); start one with "
            f"`rosmaster --core -p {parsed.port or 11311}` or set ROS_MASTER_URI"
        ) from None
