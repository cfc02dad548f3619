"""The world node's run parameters: how a trial is run, beside what the world is (params.py).

nodes/world_node.py declares one ROS parameter per field (nodes/ros_params.py) and checks them
with `check_run_params`; the orchestrator sets them from the config's `runtime` section
(experiment/processes.py write_params_file). The config's fields of the same name
(experiment/config.py RuntimeConfig: mode, realtime_rate, unresponsive_timeout_s,
startup_timeout_s, emulate) take their defaults, choices and bounds from here. Field metadata
as in params.py: `doc`, `choices`, `ge`, `gt`, `le`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from swarm_nav.core.params import ControllerParams, _p


@dataclass(frozen=True, slots=True)
class WorldRunParams:
    seed: int = _p(1, "trial seed: the world's noise derives from it")
    roster_file: str = _p("", "YAML file with `robots: [{id, role, x, y, theta}]`")
    # Without a roster file, the roster is these three lists.
    robot_ids: tuple[int, ...] = _p((0, 1), "robot ids (when no roster_file is given)")
    robot_roles: tuple[str, ...] = _p(("T", "D"), "role of each robot id: T, D or F")
    robot_poses: tuple[float, ...] = _p(
        (0.8, 0.8, 0.0, -0.8, -0.8, 0.0), "x, y, theta of each robot id, flattened (m, m, rad)")
    mode: str = _p("lockstep", "lockstep (deterministic) or realtime",
                   choices=("lockstep", "realtime"))
    realtime_rate: float = _p(
        0.0, "sim seconds per wall second to pace the ticks to; 0: lockstep as fast as the "
             "barrier allows, realtime mode at 1. Pacing only delays a tick, so a paced lockstep "
             "trial gives the same trajectory", ge=0)
    unresponsive_timeout_s: float = _p(
        5.0, "wall-clock seconds a robot may miss the tick barrier before it is declared "
             "unresponsive", gt=0)
    resend_period_s: float = _p(
        1.0, "wall-clock seconds after which a robot that has not answered gets its frame again",
        gt=0)
    startup_timeout_s: float = _p(
        60.0, "wall-clock seconds to wait for every robot (and the recorder) before tick 0",
        gt=0)
    expect_recorder: bool = _p(
        False, "wait until a recorder subscribes to every topic before tick 0")
    markers_rate_hz: float = _p(
        5.0, "publish /world/markers at most this often in wall time (0: never); viewers want a "
             "few Hz whatever the sim speed, and a MarkerArray costs about 2 ms to build", ge=0)
    uncounted_subscriber: str = _p(
        "", "name of a node whose subscriptions do not count at start-up (the live Foxglove "
            "bridge subscribes to everything: it must neither stand in for a robot or the "
            "recorder, nor hold tick 0 back)")
    result_file: str = _p(
        "", "write the trial's outcome and events here as JSON at the end")
    exit_on_finish: bool = _p(True, "exit when the referee ends the trial")
    avoid_distance_m: float = _p(
        ControllerParams().avoid_distance_m,
        "the robots' controller.avoid_distance_m, for the crowding measure of obstacle-"
        "avoidance starts only (world/crowding.py); changes no trajectory", ge=0)
    emulate: str = _p(
        "none", "none: SensorFrames in, TwistStamped out; epuck_ros2: play every robot's e-puck2 "
                "driver and range-and-bearing board instead, for epuck_bridge (realtime only)",
        choices=("none", "epuck_ros2"))


def field_errors(params: Any, prefix: str = "") -> list[str]:
    """What breaks the `choices` and bounds in the metadata of a params dataclass's fields
    (recursively), one line per field: "name: value; allowed: ..." or "name: value; must be
    >= bound"."""
    errors = []
    for f in dataclasses.fields(params):
        value = getattr(params, f.name)
        name = f"{prefix}{f.name}"
        if dataclasses.is_dataclass(value):
            errors += field_errors(value, f"{name}.")
            continue
        meta = f.metadata or {}
        if "choices" in meta and value not in meta["choices"]:
            errors.append(f"{name}: {value!r}; allowed: {', '.join(meta['choices'])}")
        for key, op, ok in (("ge", ">=", lambda v, b: v >= b), ("gt", ">", lambda v, b: v > b),
                            ("le", "<=", lambda v, b: v <= b)):
            if key in meta and not ok(value, meta[key]):
                errors.append(f"{name}: {value}; must be {op} {meta[key]:g}")
                break
    return errors


def check_run_params(params: WorldRunParams) -> None:
    """Raise ValueError naming the first parameter that is out of its rules."""
    errors = field_errors(params)
    if errors:
        raise ValueError(f"parameter {errors[0]}")
    if params.emulate != "none" and params.mode != "realtime":
        raise ValueError("parameter emulate: epuck_ros2 needs mode realtime (the drivers "
                         "and the bridges run on the wall clock)")
    ids, roles, poses = params.robot_ids, params.robot_roles, params.robot_poses
    if not params.roster_file and not (len(ids) == len(roles) and len(poses) == 3 * len(ids)):
        raise ValueError("robot_ids, robot_roles and robot_poses (3 per robot) disagree")
