"""A whole trial in one process, without middleware: the world, every robot's controller and an
in-memory bus that does exactly what the ROS graph does each tick.

It is the test oracle (the ROS run of the same config and seed gives the same trajectory) and
the fast path for large sweeps. Nothing here imports rclpy.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from swarm_nav.controllers import make_controller
from swarm_nav.core.params import ControllerParams, WorldParams
from swarm_nav.core.seeding import robot_rng
from swarm_nav.core.types import EventKind, RobotSpec, TrialEvent
from swarm_nav.core.validation import DropCounter, sanitize_frame
from swarm_nav.world.world import World

OUTCOMES = {EventKind.TARGET_REACHED: "reached", EventKind.TIMEOUT: "timeout"}


@dataclass
class InProcessResult:
    outcome: str  # reached | timeout | error
    ticks: int
    sim_time_s: float
    events: tuple[TrialEvent, ...]
    robot_ids: tuple[int, ...]
    # poses[k, i] = (x, y, theta) of robot_ids[i] at tick k, for k = 0 .. ticks
    poses: np.ndarray
    dropped: dict[int, dict] = field(default_factory=dict)

    @property
    def time_to_target_s(self) -> float | None:
        return self.sim_time_s if self.outcome == "reached" else None

    def trajectory(self, robot_id: int) -> np.ndarray:
        return self.poses[:, self.robot_ids.index(robot_id), :]


def run_trial(
    world_params: WorldParams,
    controller_params: ControllerParams,
    roster: Sequence[RobotSpec],
    seed: int,
    max_ticks: int | None = None,
) -> InProcessResult:
    world = World(world_params, roster, seed)
    dt_s = world_params.timing.control_period_s
    controllers = {
        r.robot_id: make_controller(
            r.robot_id, r.role, controller_params, robot_rng(seed, r.robot_id),
            world_params.robot, world_params.proximity.angles_deg,
        )
        for r in roster
    }
    drops = {rid: DropCounter() for rid in controllers}
    robot_ids = world.robot_ids
    poses = [world.poses()]
    frames = world.sense()
    world.start_event()
    while not world.finished and (max_ticks is None or world.tick < max_ticks):
        commands, transmissions = {}, {}
        for rid, frame in frames.items():
            output = controllers[rid].step(sanitize_frame(frame, drops[rid]), dt_s)
            commands[rid] = output.command
            transmissions[rid] = output.message
        # What world.step() gives, without the snapshot this runner does not need.
        world.advance(commands, transmissions)
        frames = world.sense()
        poses.append(world.poses())
    ended = next((e for e in world.events if e.ends_trial), None)
    return InProcessResult(
        outcome=OUTCOMES.get(ended.kind, "error") if ended else "error",
        ticks=world.tick,
        sim_time_s=world.sim_time_s,
        events=world.events,
        robot_ids=robot_ids,
        poses=np.stack(poses),
        dropped={rid: d.as_dict() for rid, d in drops.items()},
    )
