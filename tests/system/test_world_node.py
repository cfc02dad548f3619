"""world_node with real robot_node processes: lockstep ticks, and a robot killed mid-run."""

from __future__ import annotations

import json
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

ROSTER = {"robots": [
    {"id": 0, "role": "T", "x": 0.8, "y": 0.8, "theta": 0.0},
    {"id": 1, "role": "D", "x": -0.8, "y": -0.8, "theta": 1.0},
    {"id": 2, "role": "F", "x": 0.0, "y": 0.0, "theta": 2.0},
]}


def start(module: str, env: dict, log: Path, *ros_args: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", f"swarm_nav.nodes.{module}", "--ros-args", *ros_args],
        env=env, stdout=open(log, "wb"), stderr=subprocess.STDOUT, start_new_session=True)


def start_robots(env: dict, tmp_path: Path, robots: list[dict],
                 *extra: str) -> dict[int, subprocess.Popen]:
    procs = {}
    for r in robots:
        rid = r["id"]
        procs[rid] = start(
            "robot_node", env, tmp_path / f"robot_{rid}.log", "-r", f"__ns:=/robot_{rid:02d}",
            "-p", f"robot_id:={rid}", "-p", f"role:={r['role']}", "-p", "seed:=5",
            "-p", f"summary_file:={tmp_path / f'robot_{rid}.json'}", *extra)
    return procs


def stop(procs) -> None:
    for p in procs:
        if p.poll() is None:
            p.send_signal(signal.SIGINT)
    for p in procs:
        try:
            p.wait(timeout=10)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


@pytest.fixture
def roster_file(tmp_path: Path) -> Path:
    path = tmp_path / "roster.yaml"
    path.write_text(yaml.safe_dump(ROSTER))
    return path


def test_lockstep_trial_runs_every_tick(ros_env, tmp_path: Path, roster_file: Path) -> None:
    robots = start_robots(ros_env, tmp_path, ROSTER["robots"])
    result_file = tmp_path / "world.json"
    world = start("world_node", ros_env, tmp_path / "world.log",
                  "-p", f"roster_file:={roster_file}", "-p", "timing.time_limit_s:=15.0",
                  "-p", f"result_file:={result_file}", "-p", "seed:=5")
    try:
        assert world.wait(timeout=120) == 0, (tmp_path / "world.log").read_text()
    finally:
        stop([world, *robots.values()])
    result = json.loads(result_file.read_text())
    kinds = [e["kind"] for e in result["events"]]
    assert kinds[0] == "TRIAL_STARTED"
    assert result["outcome"] in ("reached", "timeout")
    if result["outcome"] == "timeout":
        assert result["ticks"] == 150 and kinds[-1] == "TIMEOUT"
    assert result["unresponsive"] == []
    # Every robot answered every tick the world stepped (plus the final frame).
    for rid in robots:
        summary = json.loads((tmp_path / f"robot_{rid}.json").read_text())
        assert summary["last_tick"] >= result["ticks"] - 1
        assert summary["dropped_messages"]["total"] == 0


def test_killed_robot_is_declared_unresponsive(ros_env, tmp_path: Path,
                                               roster_file: Path) -> None:
    # D crawls (1 mm/s, 2.3 m from T): the trial cannot end before the robot is declared.
    robots = start_robots(ros_env, tmp_path, ROSTER["robots"],
                          "-p", "controller.cruise_speed_mps:=0.001")
    result_file = tmp_path / "world.json"
    timeout_s = 2.0
    world = start("world_node", ros_env, tmp_path / "world.log",
                  "-p", f"roster_file:={roster_file}", "-p", "timing.time_limit_s:=600.0",
                  "-p", f"unresponsive_timeout_s:={timeout_s}",
                  "-p", f"result_file:={result_file}")
    log = tmp_path / "world.log"
    try:
        deadline = time.monotonic() + 60
        while "tick 0 after" not in log.read_text() and time.monotonic() < deadline:
            time.sleep(0.1)
        time.sleep(0.5)
        robots[2].send_signal(signal.SIGKILL)
        killed_at = time.time()
        robots[2].wait(timeout=5)
        assert world.wait(timeout=300) == 0, log.read_text()
    finally:
        stop([world, *robots.values()])
    result = json.loads(result_file.read_text())
    events = [e for e in result["events"] if e["kind"] == "ROBOT_UNRESPONSIVE"]
    assert [e["robot_id"] for e in events] == [2]
    assert result["unresponsive"] == [2]
    # Declared at the tick it stopped answering, and the trial went on to its own end.
    assert 0 < events[0]["tick"] < result["ticks"]
    assert result["outcome"] in ("reached", "timeout")
    # Declared within the timeout of the kill (the log line carries the wall time), with
    # slack for a loaded machine; never before the timeout could have expired.
    line = next(x for x in log.read_text().splitlines() if "event ROBOT_UNRESPONSIVE" in x)
    declared_at = float(re.search(r"\[(\d+\.\d+)\]", line).group(1))
    assert timeout_s - 0.5 <= declared_at - killed_at <= timeout_s + 3.0, line
