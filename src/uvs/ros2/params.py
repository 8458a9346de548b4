"""The run configuration as ROS 2 parameters of the UVS node, derived from its pydantic model.

Every field of :class:`~uvs.runs.config.RunConfig` (the model is passed in: the wiring's) is a
parameter named by its dotted path
(``servo.alpha``, ``ros2.controller``, ...), so a params file lays the sections out as the TOML
file does (``ros2/uvs_ros2/config/params.yaml``, under ``uvs_servo: ros__parameters:``). Types,
ranges and descriptions come from the model (:func:`parameters`); a field whose default is none
is a typed parameter left unset. :func:`from_arguments` reads what ``--ros-args``
(``--params-file``, ``-p``) gives the node, for the model to validate with every other input;
:func:`declare` declares the running node's parameters, read-only, with the values the run uses.
"""

from __future__ import annotations

import math
import types
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, Union, get_args, get_origin

import annotated_types
from pydantic import BaseModel

from uvs.errors import ConfigError
from uvs.ros2.env import Graph

INT64 = 2**63 - 1
# the parameters every rclpy node declares itself (use_sim_time true means ros2.use_sim_time)
BUILTIN = ("use_sim_time", "start_type_description_service")


@dataclass(frozen=True)
class Declared:
    """One parameter: its name, ROS type (``rclpy.Parameter.Type`` name), default (None:
    unset), bounds and what the description says."""

    name: str
    kind: str  # BOOL, INTEGER, DOUBLE, STRING, INTEGER_ARRAY, DOUBLE_ARRAY, STRING_ARRAY
    default: Any
    low: float | None = None
    high: float | None = None
    description: str = ""
    constraints: str = ""


def parameters(model: type[BaseModel]) -> list[Declared]:
    """Every field of ``model`` (the run configuration's, RunConfig) as a parameter, its
    sections flattened to dotted names."""
    return list(_fields(model, ""))


def _fields(model: type[BaseModel], prefix: str):  # noqa: ANN202 (Iterator[Declared])
    for name, info in model.model_fields.items():
        annotation = info.annotation
        if isinstance(annotation, type) and issubclass(annotation, BaseModel):
            yield from _fields(annotation, f"{prefix}{name}.")
            continue
        base, choices = _base(annotation)
        low = high = None
        notes = []
        for meta in info.metadata:
            if isinstance(meta, annotated_types.Ge | annotated_types.Gt):
                low = meta.ge if isinstance(meta, annotated_types.Ge) else meta.gt
                notes += [] if isinstance(meta, annotated_types.Ge) else [f"> {low}"]
            elif isinstance(meta, annotated_types.Le | annotated_types.Lt):
                high = meta.le if isinstance(meta, annotated_types.Le) else meta.lt
                notes += [] if isinstance(meta, annotated_types.Le) else [f"< {high}"]
            elif getattr(meta, "pattern", None):
                notes.append(f"matches {meta.pattern}")
        if choices:
            notes.append(f"one of {', '.join(map(str, choices))}")
        default = info.default
        yield Declared(
            prefix + name,
            _KINDS[base],
            str(default) if isinstance(default, Path) else default,
            low,
            high,
            info.description or "",
            "; ".join(notes),
        )


_KINDS = {
    bool: "BOOL",
    int: "INTEGER",
    float: "DOUBLE",
    str: "STRING",
    list[int]: "INTEGER_ARRAY",
    list[float]: "DOUBLE_ARRAY",
    list[str]: "STRING_ARRAY",
}


def _base(annotation: Any) -> tuple[Any, tuple[Any, ...]]:
    """The parameter's Python type (None left out of an Optional; a Literal's values' type;
    a Path as str) and the Literal's values."""
    if get_origin(annotation) in (Union, types.UnionType):
        (annotation,) = [a for a in get_args(annotation) if a is not type(None)]
    if get_origin(annotation) is Literal:
        choices = get_args(annotation)
        return type(choices[0]), choices
    return (str if annotation is Path else annotation), ()


def descriptor(declared: Declared, read_only: bool = False):  # noqa: ANN201 (ParameterDescriptor)
    """The ``rcl_interfaces/ParameterDescriptor`` of ``declared`` (with its range)."""
    from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
    from rclpy.parameter import Parameter

    d = ParameterDescriptor(
        name=declared.name,
        type=Parameter.Type[declared.kind].value,
        description=declared.description,
        additional_constraints=declared.constraints,
        read_only=read_only,
    )
    if declared.low is None and declared.high is None:
        return d
    if declared.kind == "DOUBLE":
        low = -math.inf if declared.low is None else float(declared.low)
        high = math.inf if declared.high is None else float(declared.high)
        d.floating_point_range = [FloatingPointRange(from_value=low, to_value=high, step=0.0)]
    elif declared.kind == "INTEGER":
        low = -INT64 - 1 if declared.low is None else int(declared.low)
        high = INT64 if declared.high is None else int(declared.high)
        d.integer_range = [IntegerRange(from_value=low, to_value=high, step=0)]
    return d


def declare(node, config: BaseModel) -> None:  # noqa: ANN001 (rclpy Node)
    """Declare every parameter on ``node``, read-only, with ``config``'s values (the run's, not
    the overrides': flags may have replaced a params file's values)."""
    from rclpy.parameter import Parameter

    values = config.model_dump(mode="json")
    for declared in parameters(type(config)):
        value = values
        for key in declared.name.split("."):
            value = value[key]
        node.declare_parameter(
            declared.name,
            Parameter.Type[declared.kind] if value is None else value,
            descriptor(declared, read_only=True),
            ignore_override=True,
        )


def from_arguments(ros_args: Sequence[str], node_name: str) -> dict[str, Any]:
    """The parameters ``--ros-args ros_args`` (params files, ``-p``) give node ``node_name``,
    as a nested configuration dict (its keys and values checked by the model, as a TOML
    file's). Joins no graph beyond creating one node in a context of its own."""
    if not ros_args:
        return {}
    from rclpy.node import Node

    try:
        graph = Graph(args=ros_args, private=False)
    except Exception as exc:  # rcl refuses the arguments (a params file it cannot parse)
        raise ConfigError([f"--ros-args {' '.join(ros_args)} is invalid: {exc}"]) from None
    try:
        node = Node(
            node_name,
            context=graph.context,
            automatically_declare_parameters_from_overrides=True,
            start_parameter_services=False,
            enable_rosout=False,
        )
        values = {name: p.value for name, p in node.get_parameters_by_prefix("").items()}
        node.destroy_node()
    finally:
        graph.close()
    given = {name: value for name, value in values.items() if name not in BUILTIN}
    if values.get("use_sim_time"):
        given.setdefault("ros2.use_sim_time", True)
    nested: dict[str, Any] = {}
    for name, value in given.items():
        *sections, leaf = name.split(".")
        section = nested
        for key in sections:
            section = section.setdefault(key, {})
        section[leaf] = value if isinstance(value, str | bool | int | float) else list(value)
    return nested
