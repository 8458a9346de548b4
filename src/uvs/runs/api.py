"""``uvs.run``: build a run from a configuration, execute it and write its folder, in one call.

The commands do the same (``uvs demo``, ``uvs servo --config``); this is the call for scripts.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from uvs.errors import validated
from uvs.runs.build import build
from uvs.runs.config import RunConfig, load_config, merge
from uvs.runs.record import record, record_failure, run_folder


@dataclass(frozen=True)
class RunRecord:
    """A finished run: its folder (step log, summary, plots, video) and its ``summary.json``."""

    folder: Path
    summary: dict[str, Any]

    @property
    def success(self) -> bool:
        return bool(self.summary["success"])

    @property
    def outcome(self) -> str:
        """reached, step_budget, diverged, features_lost, stopped, degenerate or fault."""
        return str(self.summary["outcome"])

    @property
    def reason(self) -> str:
        return str(self.summary["reason"])


def run(
    config: RunConfig | str | os.PathLike[str] | None = None,
    *,
    out: str | os.PathLike[str] | None = None,
    overrides: Mapping[str, Any] | None = None,
    name: str = "run",
) -> RunRecord:
    """Run ``config`` (a :class:`RunConfig`, a TOML file, an example's name such as
    ``"wam_3dof"``, or None: the demo's run) with ``overrides`` (nested fields, as ``--set``:
    ``{"servo": {"alpha": 0.3}}``), recorded to a new folder ``{name}-seed{seed}-{time}`` under
    ``out`` (default: the configuration's ``recording.out``).

    Bad input raises (:class:`~uvs.errors.ConfigError`, :class:`~uvs.errors.ParameterError`)
    before anything moves; a failure during the run is its outcome (``fault``), recorded.
    """
    given = dict(overrides or {})
    if out is not None:
        given = merge(given, {"recording": {"out": str(out)}})
    if isinstance(config, RunConfig):
        config = validated(RunConfig, **merge(config.model_dump(), given))
    else:
        config = load_config(config, given)
    with build(config) as built:
        folder = run_folder(built, name)
        try:
            record(built, folder)
        except Exception as exc:  # the run started: a failure is its outcome
            record_failure(folder, config, f"{type(exc).__name__}: {exc}")
    return RunRecord(folder, json.loads((folder / "summary.json").read_text(encoding="utf-8")))
