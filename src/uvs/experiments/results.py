"""A sweep's results file: JSON lines, one finished episode each, appended as they finish.

A sweep that resumes reads the done (configuration hash, seed) pairs back and runs the rest; a
last line cut short by an interruption is dropped.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import IO, Any

import numpy as np

from uvs.errors import ParameterError
from uvs.experiments.episode import EpisodeResult

Key = tuple[str, int]


def _plain(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"{type(value).__name__} is not JSON")


class ResultsFile:
    """The JSONL file at ``path``: :meth:`read` the done episodes, :meth:`append` new ones."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self._file: IO[str] | None = None

    def read(self) -> dict[Key, EpisodeResult]:
        """The episodes recorded so far (none if there is no file); drops a cut-off last line."""
        if not self.path.exists():
            return {}
        text = self.path.read_text(encoding="utf-8")
        complete = text[: text.rfind("\n") + 1]
        if complete != text:  # an interrupted write: keep whole lines only
            with self.path.open("r+", encoding="utf-8") as file:
                file.truncate(len(complete.encode()))
        done = {}
        for number, line in enumerate(complete.splitlines(), 1):
            try:
                fields = json.loads(line)
                warnings = tuple(fields.pop("warnings", ()))
                record = EpisodeResult(**fields, warnings=warnings)
            except (ValueError, TypeError) as exc:
                raise ParameterError(
                    "results", f"{self.path}:{number}", f"an episode record per line ({exc})"
                ) from None
            done[record.key] = record
        return done

    def append(self, record: EpisodeResult) -> None:
        """Add ``record`` as one line, on disk before this returns."""
        if self._file is None:
            self._file = self.path.open("a", encoding="utf-8")
        self._file.write(json.dumps(dataclasses.asdict(record), default=_plain) + "\n")
        self._file.flush()

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None

    def __enter__(self) -> ResultsFile:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()
