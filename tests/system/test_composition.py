"""Several robot nodes per process (runtime.robots_per_process): the same trajectory as one
process per robot and as the in-process oracle, and a dead process takes its robots with it."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import waits
from rosbags.highlevel import AnyReader
from test_orchestrator import kill_during_trial, poses_from_bag, run, trial_dirs

from swarm_nav.core.roster import roster_from_dicts
from swarm_nav.experiment.composition import robot_groups, robots_per_process
from swarm_nav.experiment.config import load_experiment
from swarm_nav.experiment.inprocess import run_trial

EIGHT = ["populations=[8]", "timing.time_limit_s=15", "seed=3", "algorithms=[cardinality]"]


def test_the_automatic_rule() -> None:
    assert [robots_per_process(n) for n in (2, 28, 29, 48, 96, 192, 200)] == [
        1, 1, 2, 2, 4, 7, 8]
    assert robot_groups([5, 1, 2, 9, 7, 3, 4, 8], 3) == [(1, 2, 3), (4, 5, 7), (8, 9)]
    assert len(robot_groups(range(192))) == 28


@pytest.fixture(scope="module")
def by_k(tmp_path_factory) -> dict[int, Path]:
    trials = {}
    for k in (1, 3):  # 3: an uneven split of 8 robots, 3 + 3 + 2
        out = tmp_path_factory.mktemp(f"k{k}") / "run"
        args = [a for o in [*EIGHT, f"runtime.robots_per_process={k}"] for a in ("--set", o)]
        result = run(["--out", str(out), "--quiet", "--no-plots", *args])
        assert result.returncode == 0, result.stderr
        (trials[k],) = trial_dirs(out)
    return trials


def test_every_split_gives_the_in_process_trajectory(by_k) -> None:
    poses = {k: poses_from_bag(trial / "bag") for k, trial in by_k.items()}
    data = json.loads((by_k[3] / "trial.json").read_text())
    experiment = load_experiment(None, EIGHT)
    oracle = run_trial(experiment.world_params(), experiment.controller_params("cardinality"),
                       roster_from_dicts(data["roster"]), data["seed"])
    assert oracle.ticks == data["ticks"] == 150
    assert np.array_equal(poses[1], oracle.poses)
    assert np.array_equal(poses[3], oracle.poses)
    assert np.ptp(oracle.poses[:, 1, 0]) > 0.05  # D moved


def test_composed_robots_are_nodes_of_their_own(by_k) -> None:
    data = json.loads((by_k[3] / "trial.json").read_text())
    assert data["problems"] == [] and data["unresponsive"] == []
    robot_processes = [p for p in data["processes"] if p["name"].startswith("robot")]
    assert [(p["name"], p["robots"]) for p in robot_processes] == [
        ("robots:0-2", [0, 1, 2]), ("robots:3-5", [3, 4, 5]), ("robots:6-7", [6, 7])]
    assert waits.out_of_order_exits({**data, "processes": robot_processes}) == {}
    by_id = {r["id"]: r for r in data["robots"]}
    assert sorted(by_id) == list(range(8))
    assert by_id[3]["pid"] == by_id[5]["pid"] != by_id[6]["pid"]
    assert all(r["ticks"] == data["ticks"] + 1 or r["ticks"] == data["ticks"]
               for r in by_id.values())
    assert (by_k[3] / "logs" / "robots_03-05.log").is_file()
    # Each robot its own namespace and topics, each answer from its own node.
    with AnyReader([by_k[3] / "bag"]) as reader:
        topics = {c.topic for c in reader.connections}
    assert {f"/robot_{i:02d}/cmd_vel" for i in range(8)} <= topics
    assert {f"/robot_{i:02d}/sensors" for i in range(8)} <= topics
    for i in range(8):
        summary = json.loads((by_k[3] / "robots" / f"robot_{i:02d}.json").read_text())
        assert summary["robot_id"] == i


def test_a_dead_process_takes_its_robots_and_the_trial_goes_on(tmp_path) -> None:
    trial, victim = kill_during_trial(
        tmp_path / "run", ["--set", "populations=[8]", "--set", "runtime.robots_per_process=3",
                           "--set", "timing.time_limit_s=30"], "robots_03-05")
    data = json.loads((trial / "trial.json").read_text())
    gone = [r for r in data["robots"] if r["exited_early"]]
    assert [r["id"] for r in gone] == [3, 4, 5]
    assert all(r["pid"] == victim and r["exit_code"] == -9 for r in gone)
    (problem,) = [p for p in data["problems"] if "exited" in p]
    assert "robots:3-5" in problem and "hosting robots 3, 4, 5" in problem
    assert data["unresponsive"] == [3, 4, 5]
    assert sorted(e["robot_id"] for e in data["events"] if e["kind"] == "ROBOT_UNRESPONSIVE") == [
        3, 4, 5]
    assert data["events"][-1]["kind"] in ("TARGET_REACHED", "TIMEOUT")  # the referee ended it
    assert waits.out_of_order_exits(
        {**data, "robots": [r for r in data["robots"] if not r["exited_early"]]}, "robots") == {}


def test_thirty_robots_on_the_ros_path(tmp_path) -> None:
    # Past the 28 processes LOCALHOST discovery allows: two robots per process, automatically.
    overrides = ["populations=[30]", "arena.side_m=3.2", "timing.time_limit_s=3", "seed=5",
                 "algorithms=[cardinality]"]
    out = tmp_path / "run"
    result = run(["--out", str(out), "--quiet", "--no-plots",
                  *[a for o in overrides for a in ("--set", o)]])
    assert result.returncode == 0, result.stderr
    (trial,) = trial_dirs(out)
    data = json.loads((trial / "trial.json").read_text())
    assert data["problems"] == [] and data["unresponsive"] == []
    assert len([p for p in data["processes"] if p["name"].startswith("robots:")]) == 15
    experiment = load_experiment(None, overrides)
    oracle = run_trial(experiment.world_params(), experiment.controller_params("cardinality"),
                       roster_from_dicts(data["roster"]), data["seed"])
    assert np.array_equal(poses_from_bag(trial / "bag"), oracle.poses)
