"""swarm_nav's own algorithms, registered like any plugin (setup.py's `swarm_nav.algorithms`
entry points name the objects below, registry.BUILTIN_ENTRY_POINTS). They take no parameters of
their own: the shared controller section (core/params.py ControllerParams) configures them.
What sets them apart is the classes their factories build and the Rules those get
(robots.RULES: relaying, homing, adapting)."""

from __future__ import annotations

from .hoff import HoffForagerController, HoffSeekerController
from .registry import Algorithm, Build, Factory
from .robots import ForagerController, SeekerController, TargetController, rules_of


def _target(b: Build) -> TargetController:
    return TargetController(b.robot_id)


def _mobile(cls: type, name: str) -> Factory:
    rules = rules_of(name)

    def build(b: Build):
        return cls(b.robot_id, b.params, b.streams, b.limits, b.proximity_angles_deg, rules)

    build.__qualname__ = f"{cls.__name__}[{name}]"
    return build


def _builtin(name: str, description: str, seeker: type = SeekerController,
             forager: type = ForagerController) -> Algorithm:
    return Algorithm(name, _target, _mobile(seeker, name), _mobile(forager, name),
                     description=description)


# F as the built-ins relay: what a plugin changing only D can reuse (the example plugin does).
_forager = _mobile(ForagerController, "can")

RANDOM_WALK = _builtin("random_walk", "D ignores messages (the no-information floor)")
RANDOM_WALK_HOMING = _builtin("random_walk_homing",
                              "D steers to T only while it hears T itself")
CAN = _builtin("can", "Ducatelle et al.: least effective distance")
CARDINALITY = _builtin("cardinality", "least cardinality, then distance; corrective moves")
ADAPTIVE = _builtin("adaptive", "can or cardinality by locally sensed density")
HOFF_CARDINALITY = _builtin("hoff_cardinality", "Hoff et al.'s beacons",
                            HoffSeekerController, HoffForagerController)

BUILTINS = (RANDOM_WALK, RANDOM_WALK_HOMING, CAN, CARDINALITY, ADAPTIVE, HOFF_CARDINALITY)
