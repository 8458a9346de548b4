"""uvs: uncalibrated visual servoing of robot arms with RGB-D cameras.

``uvs.run(config, out=...)`` builds a run, executes it and writes its folder
(:func:`uvs.runs.api.run`); ``uvs.RunConfig`` is its configuration. Both are imported on first
use, so ``import uvs`` (and ``uvs --help``) loads none of numpy, OpenCV or MuJoCo.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"
__all__ = ["RunConfig", "RunRecord", "__version__", "run"]

if TYPE_CHECKING:
    from uvs.runs.api import RunRecord, run
    from uvs.runs.config import RunConfig

_LAZY = {"run": "uvs.runs.api", "RunRecord": "uvs.runs.api", "RunConfig": "uvs.runs.config"}


def __getattr__(name: str) -> Any:
    if name not in _LAZY:
        raise AttributeError(f"module 'uvs' has no attribute {name!r}")
    import importlib

    return getattr(importlib.import_module(_LAZY[name]), name)


def __dir__() -> list[str]:
    return sorted([*globals(), *_LAZY])
