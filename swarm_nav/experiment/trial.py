"""One trial, whichever backend runs it: what it is (TrialSpec), how it is run (RuntimeOptions,
the config's `runtime` section) and what it gives (trial.json: base_result's fields, written by
write_result). The backends: processes.py (every node its own process over DDS) and
inprocess.py (one process, no middleware); both fill in the same trial.json."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from swarm_nav.core.files import write_json_atomic
from swarm_nav.core.params import ControllerParams, WorldParams
from swarm_nav.core.roster import roster_to_dicts
from swarm_nav.core.types import RobotSpec


@dataclass(frozen=True)
class TrialSpec:
    trial_id: str
    algorithm: str
    population: int
    arrangement: int
    repeat: int
    seed: int
    roster: tuple[RobotSpec, ...]
    world: WorldParams
    controller: ControllerParams
    config_digest: str = ""


@dataclass(frozen=True)
class RuntimeOptions:
    """The config's `runtime` section (config.RuntimeConfig), field for field."""

    backend: str = "processes"  # or "inprocess" (experiment/inprocess.py)
    verify: int = 0
    mode: str = "lockstep"
    record: bool = True
    unresponsive_timeout_s: float = 5.0
    startup_timeout_s: float = 60.0
    trial_wall_timeout_s: float = 900.0
    shutdown_timeout_s: float = 10.0
    robot_launch: str = "fork"  # or "exec" (config runtime.robot_launch)
    robots_per_process: int | str = "auto"  # experiment/composition.py
    sched_batch: bool = True  # robots and recorder SCHED_BATCH (supervisor.set_sched_batch)
    realtime_rate: float = 0.0  # sim s per wall s the world is paced to (0: unpaced lockstep)
    live_port: int = 0  # a Foxglove bridge serves the trial on this port (0: none)
    world: str = "sim"  # or "none": real robots, no world node (docs/hardware.md)
    emulate: str = "none"  # or "epuck_ros2": the world plays the e-puck drivers, bridges run
    discovery: str = "localhost"  # or "network" (domains.write_network_profile)
    initial_peers: tuple[str, ...] = ()
    ros_domain_id: int = 0  # 0: a free one (domains.acquire_domain)

    @property
    def bridges(self) -> bool:
        """Each robot runs behind an epuck_bridge (real or emulated e-puck drivers)."""
        return self.world == "none" or self.emulate != "none"


def base_result(spec: TrialSpec, options: RuntimeOptions, backend: str) -> dict[str, Any]:
    """trial.json's fields, the same for every backend, before the trial fills them in: a
    field one backend does not have (a process run's pids, start-up and shutdown times, its ROS
    domain) stays null in the other."""
    return {
        "trial_id": spec.trial_id,
        "config_digest": spec.config_digest,
        "backend": backend,
        "algorithm": spec.algorithm,
        "population": spec.population,
        "arrangement": spec.arrangement,
        "repeat": spec.repeat,
        "seed": spec.seed,
        "outcome": "error",  # reached | timeout | interrupted | error
        "time_to_target_s": None,
        "d_path_length_m": None,
        "sim_duration_s": None,
        "ticks": None,
        "wall_duration_s": None,
        "wall_run_s": None,
        "startup_s": None,
        # From the world's exit (or the abort) until every child was reaped.
        "shutdown_s": None,
        "ros_domain_id": None,
        "real_time_factor": None,
        "mode": options.mode,
        "recorded": options.record,
        "bag": None,
        "roster": roster_to_dicts(spec.roster),
        "robots": [],
        "processes": None,
        "events": [],
        "unresponsive": [],
        "dropped_messages": {"world": {"total": 0, "by_reason": {}}, "robots_total": 0},
        # Robot-robot contacts, avoidance starts by cause, corrective moves, D's modes
        # (core/crowding.py); null when not measured (no world, an aborted trial).
        "crowding": None,
        "problems": [],
        # Nodes whose middleware teardown hung after they wrote their results, ended by their
        # own deadline (exit -14): a process run's machine trouble that changes nothing the
        # trial measured, so not among its problems.
        "teardown_hangs": [],
    }


def write_result(trial_dir: Path, result: dict[str, Any]) -> dict[str, Any]:
    """trial.json, written atomically: a trial directory without it is an unfinished trial."""
    if result.get("bag") is None and result["recorded"] and (trial_dir / "bag").is_dir():
        result["bag"] = str(trial_dir / "bag")
    write_json_atomic(trial_dir / "trial.json", result)
    return result
