"""swarm_nav.controllers: the pure robot algorithms (T, D and F for each algorithm).

`make_controller` is the one entry point the ROS robot node and the in-process runner use; it
builds the controller of the algorithm registered under params.algorithm (registry.py: the
built-ins and installed plugins alike, docs/plugins.md). docs/algorithms.md explains every rule
and parameter.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any, Protocol

from swarm_nav.core.params import (
    ControllerParams,
    ProximityParams,
    RobotPhysicsParams,
    is_finite_number,
)
from swarm_nav.core.streams import RobotStreams
from swarm_nav.core.types import ControlOutput, Role, SensorFrame

from . import registry
from .builtin import BUILTINS
from .registry import AlgorithmError, Build
from .robots import ForagerController, SeekerController, TargetController

# swarm_nav's own algorithms (registered through setup.py's entry points like any plugin's);
# registry.names() lists every installed one.
ALGORITHMS: tuple[str, ...] = tuple(a.name for a in BUILTINS)

__all__ = [
    "ALGORITHMS",
    "AlgorithmError",
    "Controller",
    "ForagerController",
    "SeekerController",
    "TargetController",
    "make_controller",
    "validate_params",
]


class Controller(Protocol):
    robot_id: int
    role: Role

    def step(self, frame: SensorFrame, dt_s: float) -> ControlOutput:
        """One control tick: the command to drive during it and the payload to transmit."""
        ...

    def state(self) -> dict[str, Any]:
        """Small introspection dict for logs: mode, relay status, cardinality (None when
        unknown), freshness, distance_m, plus role-specific keys."""
        ...

    def counters(self) -> dict[str, Any]:
        """What the robot did, for the crowding measures: robots.Tally.as_dict() ({} for T)."""
        ...


def validate_params(params: ControllerParams) -> None:
    """Raise ValueError naming the first bad field and what it allows.

    The bounds are the fields' metadata in core/params.py, the same the experiment config uses.
    """
    for f in dataclasses.fields(params):
        value = getattr(params, f.name)
        meta = f.metadata
        key = f"controller.{f.name}"
        if f.name == "algorithm":
            try:
                registry.get(value)
            except AlgorithmError as exc:  # naming the package behind it
                raise AlgorithmError(f"{key}: {exc}") from None
            continue
        if isinstance(f.default, str) and "choices" not in meta:
            if not isinstance(value, str):
                raise ValueError(f"{key}: {value!r} must be a string")
            continue
        if "choices" in meta:
            if value not in meta["choices"]:
                raise ValueError(f"{key}: {value!r} is not one of {', '.join(meta['choices'])}")
            continue
        if isinstance(f.default, bool):
            if not isinstance(value, bool):
                raise ValueError(f"{key}: {value!r} must be true or false")
            continue
        if isinstance(f.default, int) and (not isinstance(value, int) or isinstance(value, bool)):
            raise ValueError(f"{key}: {value!r} must be an integer")
        if not is_finite_number(value):
            raise ValueError(f"{key}: {value!r} must be a finite number")
        for bound, ok, words in (
            ("gt", lambda v, b: v > b, "greater than"),
            ("ge", lambda v, b: v >= b, "at least"),
            ("le", lambda v, b: v <= b, "at most"),
        ):
            if bound in meta and not ok(value, meta[bound]):
                raise ValueError(f"{key}: {value!r} must be {words} {meta[bound]}")
    if not params.adaptive_dense_above > params.adaptive_sparse_below:
        raise ValueError(
            f"controller.adaptive_dense_above: {params.adaptive_dense_above!r} must be greater "
            f"than controller.adaptive_sparse_below ({params.adaptive_sparse_below!r})")


# The ControllerParams object make_controller validated last: a trial builds every robot's
# controller from one (frozen) object, and 1,000 robots validated it 1,000 times.
_validated: list[ControllerParams | None] = [None]


def make_controller(
    robot_id: int,
    role: Role,
    params: ControllerParams,
    streams: RobotStreams,
    limits: RobotPhysicsParams,
    proximity_angles_deg: Sequence[float] = ProximityParams().angles_deg,
) -> Controller:
    """The controller of one robot. `streams` must be that robot's own
    (swarm_nav.core.streams.robot_streams(trial_seed, robot_id)); proximity_angles_deg the sensor
    layout the world (or driver) reports proximity_m in."""
    if params is not _validated[0]:
        validate_params(params)
        _validated[0] = params
    role = Role.parse(role)
    algorithm = registry.get(params.algorithm)
    try:
        options = algorithm.options(params.plugin_params)
    except ValueError as exc:  # pydantic's ValidationError is one
        raise AlgorithmError(
            f"controller.plugin_params: bad parameters for {params.algorithm!r} (package "
            f"{registry.package_of(params.algorithm)}): {exc}") from None
    build = Build(robot_id, role, params, options, streams, limits,
                  tuple(proximity_angles_deg))
    return algorithm.factory(role)(build)
