"""The algorithm registry: every algorithm, built-in or plugin, through one entry-point group.

An installed package registers an algorithm in the entry-point group `swarm_nav.algorithms`
(setup.py `entry_points={"swarm_nav.algorithms": ["name = package.module:OBJECT"]}`); OBJECT is
an `Algorithm`: a factory for each role (T, D, F), each returning a controller with the
`Controller.step(frame, dt_s)` interface, and, when the algorithm takes parameters of its own,
a pydantic model of them (the config's `plugins: {name: {...}}`). swarm_nav's own algorithms
are registered the same way (setup.py; swarm_nav.controllers.builtin). docs/plugins.md.

Entry points are listed without importing anything; an algorithm's module is imported when the
algorithm is first asked for, and a failure there names the package that registered it. No
rclpy here: the robot node and the in-process runner both build controllers through this.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable, Sequence
from importlib import metadata
from typing import Any

from swarm_nav.core.params import ControllerParams, RobotPhysicsParams
from swarm_nav.core.streams import RobotStreams
from swarm_nav.core.types import Role

GROUP = "swarm_nav.algorithms"

# What swarm_nav's setup.py registers, in its syntax (setup.py imports nothing of the package,
# so it repeats the names; tests/unit/test_registry.py checks the installed metadata has these).
BUILTIN_NAMES = ("random_walk", "random_walk_homing", "can", "cardinality", "adaptive",
                 "hoff_cardinality")
BUILTIN_ENTRY_POINTS = tuple(f"{n} = swarm_nav.controllers.builtin:{n.upper()}"
                             for n in BUILTIN_NAMES)


class AlgorithmError(ValueError):
    """An unknown algorithm, or a registered one that cannot be loaded: one line, naming the
    package that registered it."""


@dataclasses.dataclass(frozen=True)
class Build:
    """What a controller factory gets: one robot's identity, the shared controller parameters
    (speeds, ranges, windows: core/params.py ControllerParams), the algorithm's own validated
    parameters (an instance of its params_model, None when it has none), the robot's own
    random streams, its wheel limits and the proximity sensor layout."""

    robot_id: int
    role: Role
    params: ControllerParams
    options: Any
    streams: RobotStreams
    limits: RobotPhysicsParams
    proximity_angles_deg: Sequence[float]


Factory = Callable[[Build], Any]


@dataclasses.dataclass(frozen=True)
class Algorithm:
    """A registered algorithm. `target`, `seeker` and `forager` build the controller of T, D
    and F; `params_model` (a pydantic BaseModel class, or None) validates the config's
    `plugins.<name>` section; `description` is one line for listings."""

    name: str
    target: Factory
    seeker: Factory
    forager: Factory
    params_model: type | None = None
    description: str = ""

    def factory(self, role: Role) -> Factory:
        return {Role.T: self.target, Role.D: self.seeker, Role.F: self.forager}[role]

    def options(self, given: Any) -> Any:
        """The validated parameters from a mapping or a JSON string (None without a model)."""
        if self.params_model is None:
            if given:
                raise AlgorithmError(f"algorithm {self.name!r} takes no parameters")
            return None
        if isinstance(given, str):
            return self.params_model.model_validate_json(given or "{}")
        return self.params_model.model_validate(dict(given or {}))

    def options_json(self, given: Any) -> str:
        """The parameters, defaults filled in, as the canonical JSON a robot node receives
        ("" without a model)."""
        import json

        options = self.options(given)
        if options is None:
            return ""
        return json.dumps(options.model_dump(mode="json"), sort_keys=True,
                          separators=(",", ":"))


def _entry_points() -> Sequence[metadata.EntryPoint]:
    return tuple(metadata.entry_points(group=GROUP))


def _package(ep: metadata.EntryPoint) -> str:
    dist = getattr(ep, "dist", None)
    return dist.name if dist is not None else ep.value.split(":")[0].split(".")[0]


@functools.cache
def _registered() -> dict[str, metadata.EntryPoint]:
    """name -> entry point. Two packages registering one name is an error naming both. A
    source tree used without its install (stale metadata without swarm_nav's own entries)
    still finds the built-ins, from the same table setup.py registers."""
    found: dict[str, metadata.EntryPoint] = {}
    for ep in _entry_points():
        if ep.name in found and found[ep.name].value != ep.value:
            raise AlgorithmError(
                f"algorithm {ep.name!r} is registered by two packages: "
                f"{_package(found[ep.name])} ({found[ep.name].value}) and {_package(ep)} "
                f"({ep.value}); uninstall one")
        found[ep.name] = ep
    for line in BUILTIN_ENTRY_POINTS:
        name, value = (s.strip() for s in line.split("=", 1))
        found.setdefault(name, metadata.EntryPoint(name, value, GROUP))
    return found


def names() -> tuple[str, ...]:
    """Every registered algorithm's name (nothing imported), sorted."""
    return tuple(sorted(_registered()))


def package_of(name: str) -> str:
    """The distribution that registered `name`."""
    return _package(_registered()[name])


@functools.cache
def get(name: str) -> Algorithm:
    """The algorithm registered as `name`; AlgorithmError naming the package if it is unknown
    or fails to load."""
    registered = _registered()
    ep = registered.get(name)
    if ep is None:
        raise AlgorithmError(
            f"unknown algorithm {name!r}: installed are {', '.join(sorted(registered))} (a "
            f"plugin package registers one in the entry-point group {GROUP}; is it "
            f"pip-installed in this environment?)")
    package = _package(ep)
    try:
        algorithm = ep.load()
    except Exception as exc:  # any import-time failure of someone else's package
        raise AlgorithmError(
            f"algorithm {name!r}: package {package} failed to load {ep.value} "
            f"({type(exc).__name__}: {exc})") from exc
    if not isinstance(algorithm, Algorithm):
        raise AlgorithmError(
            f"algorithm {name!r}: package {package} registers {ep.value}, which is a "
            f"{type(algorithm).__name__}, not a swarm_nav.controllers.registry.Algorithm")
    if algorithm.name != name:
        raise AlgorithmError(
            f"algorithm {name!r}: package {package} registers {ep.value}, whose name is "
            f"{algorithm.name!r}")
    return algorithm


def clear_cache() -> None:
    """Forget what was listed and loaded (tests that install fake entry points)."""
    _registered.cache_clear()
    get.cache_clear()
