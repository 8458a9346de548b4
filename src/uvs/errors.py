"""Input validation shared by the whole library.

Every bad value raises :class:`ParameterError`, which names the parameter and the allowed range,
so the CLI can print one line and exit with status 2 before anything moves.
"""

from __future__ import annotations

import reprlib
from collections.abc import Iterable
from typing import Any

import numpy as np


class ParameterError(ValueError):
    """A parameter has a value outside its allowed range."""

    def __init__(self, name: str, value: Any, allowed: str) -> None:
        self.name, self.value, self.allowed = name, value, allowed
        super().__init__(f"{name}={_short(value)} is invalid: expected {allowed}")


_REPR = reprlib.Repr()  # bounded depth and length (keyword arguments need Python 3.12)
_REPR.maxlevel, _REPR.maxlist, _REPR.maxdict, _REPR.maxstring, _REPR.maxother = 3, 8, 4, 40, 40


def _short(value: Any) -> str:
    """``value`` for a one-line message: at most 60 characters, whatever its size or depth."""
    text = (
        np.array2string(value, precision=4) if isinstance(value, np.ndarray) else _REPR.repr(value)
    )
    return text if len(text) <= 60 else text[:57] + "..."


def finite_vector(name: str, value: Any, size: int | None = None) -> np.ndarray:
    """Return ``value`` as a 1-D float array, checking it is finite and (optionally) its size."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim != 1 or (size is not None and arr.size != size):
        allowed = f"a vector of {size} numbers" if size is not None else "a 1-D vector"
        raise ParameterError(name, value, f"{allowed}, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ParameterError(name, value, "finite numbers (no NaN or inf)")
    return arr


def positive(name: str, value: float) -> float:
    """Check ``value > 0`` and finite."""
    if not (np.isfinite(value) and value > 0):
        raise ParameterError(name, value, "a finite number > 0")
    return float(value)


def in_range(name: str, value: float, low: float, high: float, *, low_open: bool = False) -> float:
    """Check ``low <= value <= high`` (``low < value`` when ``low_open``)."""
    ok = np.isfinite(value) and (value > low if low_open else value >= low) and value <= high
    if not ok:
        raise ParameterError(name, value, f"a number in {'(' if low_open else '['}{low}, {high}]")
    return float(value)


def choice(name: str, value: str, choices: Iterable[str]) -> str:
    """Check ``value`` is one of ``choices``."""
    options = list(choices)
    if value not in options:
        raise ParameterError(name, value, f"one of {', '.join(options)}")
    return value


class Fault(RuntimeError):
    """Something failed during a run (a bad reading, a refused command, a timeout, a lost
    driver or stream): the loop ends the run as ``Outcome.FAULT`` with this message, the arm
    stopped. Never raised for bad input before anything moves (that is :class:`ParameterError`).
    """


class StaleData(Fault):
    """An arm's joint states stopped arriving, or only refused ones arrive (ROS 1 and ROS 2)."""


class DriverFault(Fault):
    """An arm's driver did not do what it was asked in time: it hung, died, refused, or its
    controllers are not the ones the run needs (ROS 1 ``wam_node``, ROS 2 ros2_control)."""


class NoTask(Fault):
    """No valid task arrived in time (from the simulated system or the GUI's pick)."""


class ConfigError(ValueError):
    """A configuration failed validation; ``problems`` lists every bad field."""

    def __init__(self, problems: list[str]) -> None:
        self.problems = problems
        super().__init__("; ".join(problems))


def validated(model: type, **values: Any) -> Any:
    """Build a pydantic ``model`` from ``values``, reporting every bad field in one ConfigError.

    Each problem reads ``field=value is invalid: why``; a cross-field check names its field by
    raising :class:`ParameterError` (its message is kept as it is).
    """
    import pydantic

    try:
        return model(**values)
    except pydantic.ValidationError as exc:
        problems = []
        for err in exc.errors():
            cause = err.get("ctx", {}).get("error")
            if isinstance(cause, ParameterError):
                problems.append(str(cause))
                continue
            name = ".".join(str(p) for p in err["loc"]) or model.__name__
            why = err["msg"].removeprefix("Value error, ")
            problems.append(f"{name}={_short(err.get('input'))} is invalid: {why}")
        raise ConfigError(problems) from None
