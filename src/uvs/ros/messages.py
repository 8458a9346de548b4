"""wam_msgs and wam_srvs without catkin: genpy generates them from the shipped definitions.

The definitions in ``definitions/`` carry exactly the field lists of barrett-ros-pkg, so their md5
sums match the real wam_node. Generated code goes to a cache folder keyed by the definitions'
hash and is imported from there.
"""

from __future__ import annotations

import hashlib
import importlib
import os
import sys
from pathlib import Path
from types import ModuleType

from uvs.ros.env import import_ros

DEFINITIONS = Path(__file__).with_name("definitions")
PACKAGES = {"wam_msgs": "msg", "wam_srvs": "srv"}


def _cache_root() -> Path:
    base = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache"))
    digest = hashlib.sha1()
    for path in sorted(DEFINITIONS.rglob("*.*")):
        digest.update(path.relative_to(DEFINITIONS).as_posix().encode() + path.read_bytes())
    return base / "uvs" / "rosmsg" / digest.hexdigest()[:12]


def _generate(root: Path) -> None:
    generator = import_ros("genpy.generator")
    initpy = import_ros("genpy.generate_initpy")
    search_path = {pkg: [str(DEFINITIONS / pkg / "msg")] for pkg in ("geometry_msgs", "wam_msgs")}
    for package, kind in PACKAGES.items():
        files = sorted(str(p) for p in (DEFINITIONS / package / kind).glob(f"*.{kind}"))
        out = root / package / kind
        gen = generator.MsgGenerator() if kind == "msg" else generator.SrvGenerator()
        if gen.generate_messages(package, files, str(out), search_path) != 0:
            raise RuntimeError(f"genpy could not generate {package}")
        initpy.write_modules(str(out))
        (root / package / "__init__.py").write_text("")


def load(package: str) -> ModuleType:
    """``wam_msgs.msg`` or ``wam_srvs.srv``, generated on first use."""
    import_ros("genpy")  # generated code imports genpy, and geometry_msgs for PoseMove
    import_ros("geometry_msgs.msg")
    root = _cache_root()
    if not (root / "wam_srvs" / "srv" / "__init__.py").exists():
        tmp = root.with_name(root.name + f".tmp{os.getpid()}")
        _generate(tmp)
        try:
            tmp.rename(root)
        except OSError:  # another process generated it first
            pass
    if str(root) not in sys.path:
        sys.path.insert(0, str(root))
    return importlib.import_module(f"{package}.{PACKAGES[package]}")
