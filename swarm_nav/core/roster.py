"""The robot roster as plain data (the form of a roster file and of a trial's results)."""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from swarm_nav.core.types import Pose2D, RobotSpec, Role


def roster_from_dicts(entries: Iterable[Mapping[str, Any]]) -> tuple[RobotSpec, ...]:
    """[{id, role, x, y, theta}, ...] -> RobotSpecs sorted by id (ValueError naming the entry)."""
    roster = []
    for index, entry in enumerate(entries):
        try:
            roster.append(
                RobotSpec(
                    robot_id=int(entry["id"]),
                    role=Role.parse(entry["role"]),
                    pose=Pose2D(
                        float(entry["x"]), float(entry["y"]), float(entry.get("theta", 0.0))
                    ),
                )
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise ValueError(f"roster entry {index}: {exc}") from None
    return tuple(sorted(roster, key=lambda r: r.robot_id))


def roster_to_dicts(roster: Sequence[RobotSpec]) -> list[dict[str, Any]]:
    return [
        {"id": r.robot_id, "role": r.role.name, "x": r.pose.x_m, "y": r.pose.y_m,
         "theta": r.pose.theta_rad}
        for r in roster
    ]
