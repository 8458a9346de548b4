"""``uvs config show|list``: the effective run configuration as TOML, and the shipped examples.

``show`` prints what ``--config`` would read (a file or an example's name, then ``--set``), every
field with its value and its description as a comment; a field left unset (null: its default
is worked out at build time, e.g. the scene's joints) is a commented-out line. Reading the
output back with ``--config`` gives the same configuration (tested).
"""

from __future__ import annotations

import argparse
import json
import re
from typing import Any

from uvs.cli.options import HelpFormatter, add_set

BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser(
        "config",
        help="the effective run configuration (what --config reads)",
        epilog="examples:\n  uvs config show\n"
        "  uvs config show --config wam_3dof --set servo.alpha=0.3 > my_run.toml\n"
        "  uvs servo --config my_run.toml\n  uvs config list",
        formatter_class=HelpFormatter,
    )
    commands = parser.add_subparsers(dest="config_command", required=True)
    show = commands.add_parser(
        "show",
        help="print the configuration a run would use, as TOML",
        epilog="examples:\n  uvs config show --config wam_2dof\n"
        "  uvs config show --config my_run.toml --set seed=3",
        formatter_class=HelpFormatter,
    )
    show.add_argument(
        "--config", help="a TOML run configuration or an example's name (default: the demo's)"
    )
    add_set(show)
    show.set_defaults(func=run_show)
    listing = commands.add_parser(
        "list",
        help="the example configurations shipped with uvs",
        epilog="examples:\n  uvs config list",
        formatter_class=HelpFormatter,
    )
    listing.set_defaults(func=run_list)


def run_show(args: argparse.Namespace) -> int:
    from uvs.runs.config import RunConfig, load_config, parse_overrides

    config = load_config(args.config, parse_overrides(args.overrides))
    print(to_toml(RunConfig, config.model_dump(mode="json")), end="")
    return 0


def run_list(_args: argparse.Namespace) -> int:
    from uvs.runs import examples

    for name in examples.names():
        kind = "grid (uvs experiment grid)" if name.startswith(examples.GRID) else "run"
        print(f"{name:20} {kind:28} {examples.FOLDER / name}.toml")
    return 0


def to_toml(model: Any, data: dict[str, Any], table: str = "") -> str:
    """``data`` (a pydantic ``model``'s JSON dump) as TOML, each field's description a comment;
    None values commented out (TOML has no null)."""
    fields = getattr(model, "model_fields", {})
    lines, tables = [], []
    for key, value in data.items():
        info = fields.get(key)
        text = " ".join((getattr(info, "description", None) or "").split())
        note = f"  # {text}" if text else ""
        if isinstance(value, dict):
            sub = getattr(info, "annotation", None)
            tables.append(to_toml(sub, value, f"{table}.{_key(key)}" if table else _key(key)))
        elif value is None:
            lines.append(f"# {_key(key)} = (unset){note}")
        else:
            lines.append(f"{_key(key)} = {_value(value)}{note}")
    head = [f"[{table}]"] if table else []
    return "\n".join(["\n".join(head + lines) + "\n", *tables]).lstrip("\n")


def _key(key: str) -> str:
    return key if BARE_KEY.match(key) else json.dumps(key)


def _value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float):
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, list):
        return "[" + ", ".join(_value(v) for v in value) + "]"
    raise TypeError(f"no TOML for {value!r}")
