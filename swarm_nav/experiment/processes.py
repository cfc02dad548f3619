"""One trial as real processes: the world node, one robot node per robot (or per group of
robots) and the recorder, on a ROS domain of its own, supervised until the referee ends the
trial, then stopped in order; its trial.json from what the nodes wrote (trial.py's fields)."""

from __future__ import annotations

import dataclasses
import json
import os
import signal
import sys
import threading
import time
from pathlib import Path
from typing import Any

import yaml

from swarm_nav.core.crowding import crowding_record
from swarm_nav.core.files import write_json_atomic
from swarm_nav.core.params import as_dict
from swarm_nav.core.roster import roster_to_dicts
from swarm_nav.core.types import Role, robot_namespace
from swarm_nav.experiment import supervisor
from swarm_nav.experiment.composition import group_name, robot_groups
from swarm_nav.experiment.domains import (
    RUNNING_FILE,
    acquire_domain,
    isolated_ros_env,
    write_network_profile,
)
from swarm_nav.experiment.trial import RuntimeOptions, TrialSpec, base_result, write_result

BRIDGE_NODE = "foxglove_bridge"  # nodes/foxglove_bridge_node.py, with --live


class _ParamsDumper(yaml.SafeDumper):
    """The world's and the robots' sections share dicts (robot, proximity): rcl's params-file
    parser refuses YAML anchors and aliases, so every value is written out in full."""

    def ignore_aliases(self, data: Any) -> bool:
        return True


def write_params_file(spec: TrialSpec, trial_dir: Path, options: RuntimeOptions) -> Path:
    world = as_dict(spec.world)  # arena, robot, medium, proximity, timing
    common = {"seed": spec.seed, **world}
    params = {
        "/world": {"ros__parameters": {
            **common,
            "roster_file": str(trial_dir / "roster.yaml"),
            "mode": options.mode,
            # A live view is for watching: paced at real time unless a rate is given.
            "realtime_rate": float(options.realtime_rate or (1.0 if options.live_port else 0.0)),
            "uncounted_subscriber": BRIDGE_NODE if options.live_port else "",
            "unresponsive_timeout_s": float(options.unresponsive_timeout_s),
            "startup_timeout_s": float(options.startup_timeout_s),
            "expect_recorder": options.record,
            "result_file": str(trial_dir / "world_result.json"),
            # The robots' avoidance threshold, for the world's crowding measure only.
            "avoid_distance_m": float(spec.controller.avoid_distance_m),
            "exit_on_finish": True,
            "emulate": options.emulate,
        }},
        "/**/robot": {"ros__parameters": {
            "seed": spec.seed,
            "use_sim_time": True,
            "control_period_s": spec.world.timing.control_period_s,
            "expect_subscribers": 2 if options.record else 1,
            "startup_timeout_s": float(options.startup_timeout_s),
            "controller": as_dict(spec.controller),
            "robot": world["robot"],
            "proximity": world["proximity"],
        }},
        "/**/epuck_bridge": {"ros__parameters": {
            "control_period_s": spec.world.timing.control_period_s,
            "useful_range_m": spec.world.proximity.range_m,
            "robot": world["robot"],
        }},
        "/recorder": {"ros__parameters": {
            "use_sim_time": options.world != "none",  # no world, no /clock
            "output_dir": str(trial_dir / "bag"),
        }},
        f"/{BRIDGE_NODE}": {"ros__parameters": {"port": int(options.live_port)}},
    }
    path = trial_dir / "params.yaml"
    path.write_text(yaml.dump(params, Dumper=_ParamsDumper, sort_keys=False))
    (trial_dir / "roster.yaml").write_text(
        yaml.safe_dump({"robots": roster_to_dicts(spec.roster)}, sort_keys=False))
    return path


def graph_nodes(spec: TrialSpec, options: RuntimeOptions) -> list[str]:
    """The fully qualified names of the nodes the trial's processes create: running.json lists
    them, so that a tool knows when it has discovered the whole graph (swarm-nav topics)."""
    nodes = [f"/{BRIDGE_NODE}"] if options.live_port else []
    nodes += ["/recorder"] if options.record else []
    nodes += ["/world"] if options.world != "none" else []
    for r in spec.roster:
        ns = robot_namespace(r.robot_id)
        nodes += [f"{ns}/epuck_bridge"] if options.bridges else []
        nodes.append(f"{ns}/robot")
    return nodes


def _ros_args(params: Path, *extra: str) -> list[str]:
    return ["--ros-args", "--params-file", str(params), *extra]


def _node_argv(module: str, params: Path, *extra: str) -> list[str]:
    return [sys.executable, "-m", f"swarm_nav.nodes.{module}", *_ros_args(params, *extra)]


def _robot_requests(spec: TrialSpec, params: Path, logs: Path, robots_dir: Path,
                    options: RuntimeOptions) -> list[dict]:
    """One robot process per group of runtime.robots_per_process robots (composition.py)."""
    roles = {r.robot_id: r.role.name for r in spec.roster}
    requests = []
    for ids in robot_groups(list(roles), options.robots_per_process):
        name = group_name(ids)
        requests.append({
            "name": (f"robot:{ids[0]}" if len(ids) == 1 else f"robots:{ids[0]}-{ids[-1]}"),
            "robot_id": ids[0] if len(ids) == 1 else None,
            "role": roles[ids[0]] if len(ids) == 1 else None,
            "robots": [(rid, roles[rid]) for rid in ids],
            "log_path": logs / f"{name}.log",
            "argv": ["--robots", ",".join(f"{rid}:{roles[rid]}" for rid in ids),
                     "--summary-dir", str(robots_dir), *_ros_args(params)]})
    return requests


def _hosted(child: supervisor.Child) -> str:
    """', hosting robots 3, 4, 5' for a process of several robots: who went with it."""
    if len(child.robots) < 2:
        return ""
    return ", hosting robots " + ", ".join(str(rid) for rid, _ in child.robots)


def _read_json(path: Path) -> dict | None:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


class TrialAborted(Exception):
    pass


class TrialInterrupted(TrialAborted):
    """The sweep was asked to stop (Ctrl-C, SIGTERM): the trial is neither a success nor a
    failure, and --resume runs it again."""


class LiveView:
    """Which trial the Foxglove bridge serves: one port, so one trial at a time (the first to
    start while none is served); the sweep's progress line names it."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self.trial_id: str | None = None

    def claim(self, trial_id: str) -> bool:
        with self._lock:
            if self.trial_id is None:
                self.trial_id = trial_id
                return True
            return False

    def release(self, trial_id: str) -> None:
        with self._lock:
            if self.trial_id == trial_id:
                self.trial_id = None


LIVE = LiveView()


def run_trial_processes(
    spec: TrialSpec, trial_dir: Path, options: RuntimeOptions,
    stop_event: threading.Event | None = None,
) -> dict[str, Any]:
    """Run one trial; returns the content of its trial.json (also written to trial_dir)."""
    live = bool(options.live_port) and LIVE.claim(spec.trial_id)
    try:
        # Another trial of the sweep has the port: this one runs as it would without --live.
        return _run_trial_processes(
            spec, trial_dir, options if live else dataclasses.replace(options, live_port=0),
            stop_event)
    finally:
        if live:
            LIVE.release(spec.trial_id)


def _run_trial_processes(
    spec: TrialSpec, trial_dir: Path, options: RuntimeOptions,
    stop_event: threading.Event | None,
) -> dict[str, Any]:
    trial_dir.mkdir(parents=True, exist_ok=True)
    live = bool(options.live_port)
    params = write_params_file(spec, trial_dir, options)
    logs = trial_dir / "logs"
    robots_dir = trial_dir / "robots"
    robots_dir.mkdir(exist_ok=True)
    stop_event = stop_event or threading.Event()
    lease = acquire_domain(exact=options.ros_domain_id or None)
    profile = (write_network_profile(trial_dir / "fastdds_network.xml", options.initial_peers)
               if options.discovery == "network" else None)
    env = isolated_ros_env(lease.domain_id, network_profile=profile)
    env["ROS_LOG_DIR"] = str(logs / "ros")  # never ~/.ros: everything stays in the run dir
    # The nodes run as `python -m swarm_nav.nodes.*`: they import the swarm_nav this
    # environment's import path gives (in a sourced colcon workspace, install/ on PYTHONPATH,
    # ahead of the virtualenv), never one in the current directory, which may be a checkout.
    # (Python >= 3.11; 3.10 ignores the variable and looks in the current directory first.)
    env["PYTHONSAFEPATH"] = "1"
    running = trial_dir / RUNNING_FILE
    write_json_atomic(running, {"trial_id": spec.trial_id, "ros_domain_id": lease.domain_id,
                                "pid": os.getpid(), "started_unix_s": time.time(),
                                **({"live_port": options.live_port} if live else {}),
                                "nodes": graph_nodes(spec, options)})
    children: list[supervisor.Child] = []
    problems: list[str] = []
    teardown_hangs: list[str] = []
    launch_wall = time.time()
    world = recorder = None
    status = "error"
    reported: set[str] = set()
    try:
        if live:  # first: its subscriptions are matched by the time tick 0 goes out
            children.append(supervisor.spawn(
                "foxglove", _node_argv("foxglove_bridge_node", params), env, logs / "foxglove.log"))
        if options.record:
            recorder = supervisor.spawn(
                "recorder", _node_argv("recorder_node", params), env, logs / "recorder.log",
                sched_batch=options.sched_batch)
            children.append(recorder)
        if options.world != "none":
            world = supervisor.spawn("world", _node_argv("world_node", params), env,
                                     logs / "world.log")
            children.append(world)
        if options.bridges:
            for r in spec.roster:
                children.append(supervisor.spawn(
                    f"bridge:{r.robot_id}", _node_argv(
                        "epuck_bridge_node", params, "-r", f"__ns:={robot_namespace(r.robot_id)}",
                        "-p", f"robot_id:={r.robot_id}",
                        "-p", f"summary_file:={robots_dir / f'bridge_{r.robot_id:02d}.json'}"),
                    env, logs / f"bridge_{r.robot_id:02d}.log"))
        requests = _robot_requests(spec, params, logs, robots_dir, options)
        if options.robot_launch == "fork":
            try:
                children += supervisor.spawn_robots(requests, env, logs / "launcher.log",
                                                    str(trial_dir), options.sched_batch)
            except supervisor.LaunchError as exc:
                children += exc.children
                raise TrialAborted(str(exc)) from exc
        else:
            for r in requests:
                children.append(supervisor.spawn(
                    r["name"], [sys.executable, "-m", "swarm_nav.nodes.robot_node", *r["argv"]],
                    env, r["log_path"], robots=r["robots"], sched_batch=options.sched_batch))
        deadline = time.monotonic() + options.trial_wall_timeout_s
        while world is None or world.alive():
            if stop_event.is_set():
                raise TrialInterrupted("interrupted")
            if time.monotonic() > deadline:
                if world is None:  # real robots: nobody referees, the run lasts its wall time
                    break
                raise TrialAborted(f"wall-clock limit {options.trial_wall_timeout_s:g} s")
            for c in children:
                if c is not world and not c.alive() and c.name not in reported:
                    reported.add(c.name)
                    supervisor.reap(c)
                    problems.append(f"{c.name} (pid {c.pid}{_hosted(c)}) exited with code "
                                    f"{c.returncode} during the trial")
            time.sleep(0.05)
        status = "finished" if world is None or world.returncode == 0 else "error"
        if world is not None and world.returncode != 0:
            problems.append(f"world exited with code {world.returncode}")
            reported.add(world.name)
    except TrialAborted as exc:
        problems.append(f"aborted: {exc}")
        status = "interrupted" if isinstance(exc, TrialInterrupted) else "aborted"
    finally:
        shutdown_started = time.monotonic()
        for killed in supervisor.stop_in_order(children, options.shutdown_timeout_s):
            problems.append(f"{killed.name} (pid {killed.pid}{_hosted(killed)}) had to be "
                            "killed")
            reported.add(killed.name)
        for c in children:  # a crash is a problem even after the trial
            if c.name not in reported and c.returncode not in (0, None):
                what = f"{c.name} (pid {c.pid}{_hosted(c)}) exited with code {c.returncode}"
                if c.returncode == -signal.SIGALRM:
                    # Its own teardown deadline (nodes/drain.py): the middleware hung while
                    # destroying the participant, after the node had written its results. A
                    # machine's trouble, not the trial's: reported apart from its problems.
                    teardown_hangs.append(f"{what} while stopping: its middleware teardown "
                                          "hung; its own deadline ended it after its results "
                                          "were written")
                else:
                    problems.append(f"{what} while stopping")
        running.unlink(missing_ok=True)
        lease.release()
    timing = {"launch_wall": launch_wall, "domain_id": lease.domain_id,
              "shutdown_s": time.monotonic() - shutdown_started,
              "teardown_hangs": teardown_hangs}
    return _write_result(spec, trial_dir, options, children, problems, status, timing)


def _d_path_length_m(bag: Path, ticks: int | None) -> float | None:
    """D's path length from the recorded /world/state, None unless the bag holds every tick
    0..ticks: no number rather than a wrong one (no bag, a killed recorder, lost messages)."""
    from swarm_nav.record.metrics import metrics_from_bag  # mcap and numpy only, no rclpy

    try:
        metrics = metrics_from_bag(bag)
    except Exception:  # no bag, or a torn one
        return None
    return metrics.d_path_length_m if metrics.states_complete and metrics.ticks == ticks else None


def _write_result(spec, trial_dir, options, children, problems, status, timing) -> dict:
    launch_wall = timing["launch_wall"]
    world_result = _read_json(trial_dir / "world_result.json") or {}
    ended = time.time()
    robots = []
    dropped_total = 0
    counters: dict[int, dict | None] = {}
    for c in children:
        for robot_id, role in c.robots:
            summary = _read_json(trial_dir / "robots" / f"robot_{robot_id:02d}.json") or {}
            counters[robot_id] = summary.get("counters")
            drops = summary.get("dropped_messages", {"total": None, "by_reason": {}})
            dropped_total += drops.get("total") or 0
            robots.append({
                "id": robot_id, "role": role, "pid": c.pid, "process": c.name,
                "exit_code": c.returncode,
                "exited_early": (not c.stopped_by_us) and c.returncode is not None,
                "ticks": summary.get("ticks"), "dropped_messages": drops,
            })
    if status == "finished":
        # No world, no referee (docs/hardware.md): a run on real robots is unjudged.
        outcome = "unjudged" if options.world == "none" else world_result.get("outcome", "error")
    else:
        outcome = "interrupted" if status == "interrupted" else "error"
    first_tick = world_result.get("first_tick_unix_s")
    sim_s = world_result.get("sim_time_s")
    wall_run = world_result.get("wall_run_s")
    result = base_result(spec, options, backend="processes")
    result.update({
        "outcome": outcome,
        "time_to_target_s": sim_s if outcome == "reached" else None,
        "d_path_length_m": (_d_path_length_m(trial_dir / "bag", world_result.get("ticks"))
                            if options.record else None),
        "sim_duration_s": sim_s,
        "ticks": world_result.get("ticks"),
        "wall_duration_s": ended - launch_wall,
        "wall_run_s": wall_run,
        "startup_s": (first_tick - launch_wall) if first_tick else None,
        "shutdown_s": timing["shutdown_s"],
        "ros_domain_id": timing["domain_id"],
        "real_time_factor": (sim_s / wall_run) if sim_s and wall_run else None,
        "bag": str(trial_dir / "bag") if options.record else None,
        "robots": robots,
        "processes": [{"name": c.name, "pid": c.pid, "exit_code": c.returncode,
                       **({"robots": [rid for rid, _ in c.robots]} if c.robots else {})}
                      for c in children],
        "events": world_result.get("events", []),
        "unresponsive": world_result.get("unresponsive", []),
        "dropped_messages": {
            "world": world_result.get("dropped_messages", {"total": 0, "by_reason": {}}),
            "robots_total": dropped_total,
        },
        "problems": problems,
        "teardown_hangs": timing["teardown_hangs"],
        "crowding": crowding_record(
            world_result.get("crowding"), counters,
            {r.robot_id: Role.parse(r.role).name for r in spec.roster},
            world_result.get("ticks")),
    })
    if options.bridges:  # each epuck_bridge's counters (docs/hardware.md)
        result["bridges"] = [
            _read_json(trial_dir / "robots" / f"bridge_{r.robot_id:02d}.json") for r in spec.roster]
    return write_result(trial_dir, result)
