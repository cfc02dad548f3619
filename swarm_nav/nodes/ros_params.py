"""Declare a parameters dataclass as ROS parameters and read it back.

One ROS parameter per field, nested dataclasses as dotted names (`medium.ir_range_m`), which is
what the nested form of a ROS params file produces. Each parameter's description is the field's
`doc` metadata (core/params.py), else its name, type and unit suffix.
"""

from __future__ import annotations

import dataclasses
from typing import Any, TypeVar

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node

P = TypeVar("P")


def _describe(f: dataclasses.Field, default: Any) -> str:
    doc = f.metadata.get("doc") if f.metadata else None
    return doc or f"{f.name} (default {default!r})"


def declare_dataclass(node: Node, defaults: P, prefix: str = "") -> P:
    """Declare every field of `defaults` (recursively) and return the values the node got."""
    values: dict[str, Any] = {}
    for f in dataclasses.fields(defaults):
        default = getattr(defaults, f.name)
        name = f"{prefix}{f.name}"
        if dataclasses.is_dataclass(default):
            values[f.name] = declare_dataclass(node, default, prefix=f"{name}.")
            continue
        ros_default: Any = list(default) if isinstance(default, tuple) else default
        if isinstance(default, tuple) and default and isinstance(default[0], float):
            ros_default = [float(v) for v in default]
        node.declare_parameter(
            name, ros_default, ParameterDescriptor(description=_describe(f, default))
        )
        value = node.get_parameter(name).value
        if isinstance(default, tuple):
            value = tuple(value)
        elif isinstance(default, float) and isinstance(value, int):
            value = float(value)
        values[f.name] = value
    return dataclasses.replace(defaults, **values)


def declare(node: Node, name: str, default: Any, description: str) -> Any:
    node.declare_parameter(name, default, ParameterDescriptor(description=description))
    return node.get_parameter(name).value
