"""The example configurations shipped with uvs (package data, ``src/uvs/examples/`` in the
repository), found by name: ``uvs servo --config wam_3dof``; a path still works and comes first.
"""

from __future__ import annotations

import os
from importlib.resources import files
from pathlib import Path

from uvs.errors import ConfigError

FOLDER = Path(str(files("uvs") / "examples"))  # a folder on disk in a wheel or editable install
SUFFIX = ".toml"
GRID = "grid_"  # the name of every parameter grid (uvs experiment grid) starts with it


def names(grids: bool | None = None) -> list[str]:
    """The shipped examples' names (file names without ``.toml``): all, only the parameter grids
    (``grids=True``) or only the run configurations (``grids=False``)."""
    every = sorted(p.stem for p in FOLDER.glob(f"*{SUFFIX}"))
    return [n for n in every if grids is None or n.startswith(GRID) == grids]


def find(config: str | os.PathLike[str]) -> Path:
    """``config`` as a file: the path when something is there, else the shipped example of that
    name (``wam_3dof`` or ``wam_3dof.toml``); :class:`ConfigError` naming them when neither is."""
    path = Path(config)
    if path.exists():
        return path
    if path.name == str(config) and path.stem in names() and path.suffix in ("", SUFFIX):
        return FOLDER / f"{path.stem}{SUFFIX}"
    raise ConfigError(
        [
            f"config={str(config)!r} is invalid: no such file, and no example of that name "
            f"(examples: {', '.join(names())})"
        ]
    )
