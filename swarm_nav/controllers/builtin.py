"""swarm_nav's own algorithms, registered like any plugin (setup.py's `swarm_nav.algorithms`
entry points name the objects below, registry.BUILTIN_ENTRY_POINTS). They take no parameters of
their own: the shared controller section (core/params.py ControllerParams) configures them."""

from __future__ import annotations

from .hoff import HoffForagerController, HoffSeekerController
from .registry import Algorithm, Build
from .robots import ForagerController, SeekerController, TargetController


def _target(b: Build) -> TargetController:
    return TargetController(b.robot_id)


def _seeker(b: Build) -> SeekerController:
    return SeekerController(b.robot_id, b.params, b.streams, b.limits, b.proximity_angles_deg)


def _forager(b: Build) -> ForagerController:
    return ForagerController(b.robot_id, b.params, b.streams, b.limits, b.proximity_angles_deg)


def _hoff_seeker(b: Build) -> HoffSeekerController:
    return HoffSeekerController(b.robot_id, b.params, b.streams, b.limits,
                                b.proximity_angles_deg)


def _hoff_forager(b: Build) -> HoffForagerController:
    return HoffForagerController(b.robot_id, b.params, b.streams, b.limits,
                                 b.proximity_angles_deg)


RANDOM_WALK = Algorithm("random_walk", _target, _seeker, _forager,
                        description="D ignores messages (the no-information floor)")
RANDOM_WALK_HOMING = Algorithm("random_walk_homing", _target, _seeker, _forager,
                               description="D steers to T only while it hears T itself")
CAN = Algorithm("can", _target, _seeker, _forager,
                description="Ducatelle et al.: least effective distance")
CARDINALITY = Algorithm("cardinality", _target, _seeker, _forager,
                        description="least cardinality, then distance; corrective moves")
ADAPTIVE = Algorithm("adaptive", _target, _seeker, _forager,
                     description="can or cardinality by locally sensed density")
HOFF_CARDINALITY = Algorithm("hoff_cardinality", _target, _hoff_seeker, _hoff_forager,
                             description="Hoff et al.'s beacons")

BUILTINS = (RANDOM_WALK, RANDOM_WALK_HOMING, CAN, CARDINALITY, ADAPTIVE, HOFF_CARDINALITY)
