"""The worlds a run is built on, one module each, found by name (as dm_control's
``suite._DOMAINS``): ``geometric``, ``mujoco`` (simulated), ``ros``, ``ros2`` (a UVS node on a
graph). Each module declares its configuration section (``SECTION``: the name of a section model
it defines, or None), its cross-field checks (``check(config)``), the fields it ignores
(``not_taken(config)``: refused unless at their defaults), and ``open(config, task, ...) -> Run``,
which builds or connects everything the run of ``config`` drives and measures (a
:class:`~uvs.protocols.Session`) and hands it to the run; nothing moves. A new world is a module
here and its entry in :data:`WORLDS` (and, with a section, that section's field in
:class:`~uvs.runs.config.RunConfig`)."""

from __future__ import annotations

from types import ModuleType

from uvs.errors import ParameterError
from uvs.runs.worlds import geometric, mujoco, ros, ros2

WORLDS: dict[str, ModuleType] = {
    "mujoco": mujoco,
    "geometric": geometric,
    "ros": ros,
    "ros2": ros2,
}


def world(name: str) -> ModuleType:
    """The module of world ``name`` (a ParameterError names the known ones)."""
    if name not in WORLDS:
        raise ParameterError("world", name, f"one of {', '.join(WORLDS)}")
    return WORLDS[name]
