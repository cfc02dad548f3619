"""run_experiment.py end to end: real processes over DDS, real bags read by independent readers."""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import waits
import yaml
from rosbags.highlevel import AnyReader

from swarm_nav.analysis.render import load_behaviours
from swarm_nav.core.roster import roster_from_dicts
from swarm_nav.core.types import Behaviour
from swarm_nav.experiment.config import load_experiment
from swarm_nav.experiment.inprocess import run_trial
from swarm_nav.experiment.sweep import trial_specs
from swarm_nav.record.metrics import load_trajectory
from swarm_nav.record.reader import bag_info

REPO = Path(__file__).resolve().parents[2]
RUN = [sys.executable, str(REPO / "run_experiment.py")]


def run(args: list[str], timeout: float = 600, **kw) -> subprocess.CompletedProcess:
    return subprocess.run([*RUN, *args], capture_output=True, text=True, timeout=timeout,
                          cwd=REPO, **kw)


def start(args: list[str]) -> subprocess.Popen:
    return subprocess.Popen([*RUN, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, cwd=REPO)


def trial_dirs(out: Path) -> list[Path]:
    return sorted(p for p in (out / "trials").iterdir() if p.is_dir())


def children_of(out: Path) -> list[int]:
    """Live processes started for this run (their command lines name its params files)."""
    pids = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            cmdline = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode()
            state = (entry / "stat").read_text().split()[2]
        except OSError:
            continue
        # World and recorder run as `-m swarm_nav.nodes.*`; robots are forked by the launcher
        # and share its command line (`-m swarm_nav.experiment.launcher --for TRIAL_DIR`).
        node = "swarm_nav.nodes" in cmdline or "swarm_nav.experiment.launcher" in cmdline
        if str(out) in cmdline and node and state != "Z":
            pids.append(int(entry.name))
    return pids


def _kind(pid: int) -> str:
    if Path(f"/proc/{pid}/comm").read_text().startswith("robot_"):
        return "robot"
    cmdline = Path(f"/proc/{pid}/cmdline").read_bytes().decode()
    return "world" if "world_node" in cmdline else "recorder" if "recorder_node" in cmdline \
        else cmdline


def wait_for_first_tick(out: Path, proc: subprocess.Popen, timeout: float = 60) -> Path:
    """The directory of the first trial of the run `proc` whose world logs its tick 0."""
    return waits.wait_until(
        lambda: next((log.parents[1] for log in out.glob("trials/*/logs/world.log")
                      if "tick 0 after" in log.read_text()), None),
        timeout, "a trial reaching tick 0", proc, poll_s=0.1)


def recorded_states(bag: Path) -> int:
    """/world/state messages the running recorder has flushed into `bag` so far."""
    if not (bag / "bag_0.mcap").is_file():
        return 0
    return bag_info(bag).counts.get("/world/state", 0)


def wait_for_no_child(out: Path, timeout: float) -> None:
    waits.wait_until(lambda: not children_of(out), timeout,
                     lambda: f"no process of the run left (left: {children_of(out)})",
                     poll_s=0.2)


def kill_during_trial(out: Path, args: list[str], comm: str) -> tuple[Path, int]:
    """Run a crawling random-walk trial (robots declared unresponsive after 2 s), SIGKILL the
    robot process named `comm` at tick 0, and wait for the run to end (it must exit 0).
    Returns the trial directory and the killed pid."""
    proc = start(["--out", str(out), "--quiet", *args, "--set",
                  "runtime.unresponsive_timeout_s=2", "--set", "algorithms=[random_walk]",
                  "--set", CRAWL])
    try:
        trial = wait_for_first_tick(out, proc)
        victim = next(pid for pid in children_of(out)
                      if Path(f"/proc/{pid}/comm").read_text().strip() == comm)
        os.kill(victim, signal.SIGKILL)
        proc.wait(timeout=300)
    finally:
        [(code, _, stderr)] = waits.stop_output(proc)  # nothing to stop once it has ended
    assert code == 0, stderr
    return trial, victim


def read_topic(bag: Path, topic: str) -> list:
    with AnyReader([bag]) as reader:
        conns = [c for c in reader.connections if c.topic == topic]
        return [reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages(conns)]


def poses_from_bag(bag: Path) -> np.ndarray:
    states = read_topic(bag, "/world/state")
    ticks = [s.tick for s in states]
    assert ticks == list(range(len(ticks))), "a /world/state tick is missing or repeated"
    return np.array([[(r.pose.x, r.pose.y, r.pose.theta) for r in s.robots] for s in states])


# --- the default experiment -------------------------------------------------------------------

@pytest.fixture(scope="module")
def default_run(tmp_path_factory) -> tuple[Path, subprocess.CompletedProcess]:
    out = tmp_path_factory.mktemp("default") / "run"
    result = run(["--out", str(out), "--quiet"])
    return out, result


# README: the default trial (config/default.yaml, deterministic) reaches T after 116.9 s.
DOCUMENTED_DEFAULT_S = 116.9


def default_oracle():
    experiment = load_experiment()
    (spec,) = trial_specs(experiment)
    return spec, run_trial(spec.world, spec.controller, spec.roster, spec.seed)


def test_default_config_end_to_end(default_run) -> None:
    out, result = default_run
    assert result.returncode == 0, result.stderr
    assert f"results: {out.resolve()}" in result.stdout
    (trial,) = trial_dirs(out)
    data = json.loads((trial / "trial.json").read_text())
    assert data["algorithm"] == "cardinality" and data["population"] == 6
    # The exact outcome: the in-process runner's, which is the documented one, and the ROS
    # run's is the same to the tick and the bit.
    spec, oracle = default_oracle()
    assert oracle.outcome == "reached" and round(oracle.sim_time_s, 6) == DOCUMENTED_DEFAULT_S
    assert data["seed"] == spec.seed
    assert (data["outcome"], data["ticks"], data["time_to_target_s"]) == (
        "reached", oracle.ticks, oracle.sim_time_s)
    assert np.array_equal(poses_from_bag(trial / "bag"), oracle.poses)
    # The crowding record: the world node's counts and the robot nodes' tallies give the
    # in-process runner's numbers (docs/algorithms.md, "Crowding measured").
    assert data["crowding"] == oracle.crowding
    assert sum(data["crowding"]["d_mode_ticks"].values()) == data["ticks"]
    assert data["crowding"]["avoidance_starts"]["wall"] + data["crowding"][
        "avoidance_starts"]["robot"] > 0
    assert data["config_digest"] == load_experiment().digest
    assert {r["id"] for r in data["robots"]} == set(range(6))
    assert all(r["pid"] > 0 for r in data["robots"])
    assert waits.out_of_order_exits(data, "robots") == {}
    assert data["problems"] == [] and data["unresponsive"] == []
    assert data["dropped_messages"]["robots_total"] == 0
    if data["outcome"] == "reached":
        assert data["time_to_target_s"] == data["sim_duration_s"] > 0
    assert data["events"][0]["kind"] == "TRIAL_STARTED"
    assert data["events"][-1]["kind"] in ("TARGET_REACHED", "TIMEOUT")
    with open(out / "summary.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["trial_id"] for r in rows] == [data["trial_id"]]
    assert rows[0]["outcome"] == data["outcome"]
    assert "cardinality" in result.stdout and "success" in result.stdout
    # ... and its pictures: the run's plots and the trial's trajectory, real PNGs.
    from PIL import Image

    for png in (out / "plots" / "time_vs_population.png", trial / "trajectory.png"):
        with Image.open(png) as image:
            assert image.format == "PNG" and min(image.size) >= 300
    assert f"trajectory: {trial / 'trajectory.png'}" in result.stdout


@pytest.mark.parametrize("target", ["directory", "file"])
def test_default_bag_decodes_with_rosbags(default_run, target: str) -> None:
    out, _ = default_run
    (trial,) = trial_dirs(out)
    data = json.loads((trial / "trial.json").read_text())
    bag = trial / "bag"
    assert (bag / "metadata.yaml").is_file() and (bag / "bag_0.mcap").is_file()
    path = bag if target == "directory" else bag / "bag_0.mcap"
    with AnyReader([path]) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        # A full schema for every type: rosbags could not deserialize without one.
        assert all(c.msgdef.data for c in reader.connections)
    assert types["/swarm/tx"] == "swarm_nav_msgs/msg/NavMessage"
    senders = {m.sender_id for m in read_topic(path, "/swarm/tx")}
    assert senders == {r["id"] for r in data["robots"]}
    # /world/state for every tick: 0 .. the final tick.
    ticks = [m.tick for m in read_topic(path, "/world/state")]
    assert ticks == list(range(data["ticks"] + 1))
    events = [m.kind for m in read_topic(path, "/experiment/events")]
    assert len(events) == len(data["events"])


# --- determinism ------------------------------------------------------------------------------

# Every source of the world's randomness switched on (range, relative range and bearing noise,
# packet loss, proximity noise) and the receiver's capacity limit, so the world's own random
# stream and its draw order are part of the comparison, not only the robots'.
NOISY = ("medium.range_noise_std_m=0.01", "medium.range_noise_rel=0.05",
         "medium.bearing_noise_std_rad=0.1", "medium.packet_loss=0.2",
         "medium.max_receptions_per_tick=1", "proximity.noise_std_m=0.002")
# A 1.2 m arena: the six robots meet within IR range often enough that every one of those
# settings changes the trajectory (checked below); in the 2 m arena nobody hears anybody in the
# first 40 s of this seed and the medium's noise would never be drawn.
SHORT_SETS = ("timing.time_limit_s=40", "seed=7", "arena.side_m=1.2", *NOISY)
SHORT = [*(arg for item in SHORT_SETS for arg in ("--set", item)), "--quiet"]


def test_same_trial_twice_and_under_load_and_in_process_give_one_trajectory(tmp_path) -> None:
    first = run(["--out", str(tmp_path / "a"), *SHORT])
    assert first.returncode == 0, first.stderr
    burners = [subprocess.Popen([sys.executable, "-c", "while True: pass"])
               for _ in range(os.cpu_count() or 2)]
    try:
        loaded = run(["--out", str(tmp_path / "b"), *SHORT])
    finally:
        waits.stop(burners, signal.SIGKILL)
    assert loaded.returncode == 0, loaded.stderr
    (ta,), (tb,) = trial_dirs(tmp_path / "a"), trial_dirs(tmp_path / "b")
    a, b = poses_from_bag(ta / "bag"), poses_from_bag(tb / "bag")
    assert np.array_equal(a, b)  # bit for bit, every robot, every tick
    data = json.loads((ta / "trial.json").read_text())
    experiment = load_experiment(None, list(SHORT_SETS))
    roster = roster_from_dicts(data["roster"])
    oracle = run_trial(experiment.world_params(), experiment.controller_params("cardinality"),
                       roster, data["seed"])
    assert oracle.outcome == data["outcome"] and oracle.ticks == data["ticks"]
    assert np.array_equal(oracle.poses, a)
    # The trajectory is not trivially constant: D moved.
    assert np.ptp(a[:, 1, 0]) > 0.1
    # ... and each of those settings did act on this trial: without any one of them it goes
    # another way.
    world = experiment.world_params()
    for key in ("range_noise_std_m", "range_noise_rel", "bearing_noise_std_rad", "packet_loss",
                "max_receptions_per_tick", "proximity.noise_std_m"):
        if key.startswith("proximity."):
            changed = dataclasses.replace(world, proximity=dataclasses.replace(
                world.proximity, noise_std_m=0.0))
        else:
            changed = dataclasses.replace(world, medium=dataclasses.replace(
                world.medium, **{key: 0}))
        other = run_trial(changed, experiment.controller_params("cardinality"), roster,
                          data["seed"], max_ticks=data["ticks"])
        assert not np.array_equal(other.poses[: len(a)], a[: len(other.poses)]), key


# The test above covers the default algorithm (cardinality); these the baseline, whose rules
# (relay odometry, a goal kept until arrival) differ from it, the no-relaying floor and the two
# beyond the paper. adaptive gets twelve robots, a short window and a low band so that robots
# do switch within the 40 s (six robots hear too little that early); the bag must show the
# switched behaviour (can). hoff_cardinality gets nine robots and a seed whose walkers reach
# T's neighbourhood early, so that beacons settle within the 40 s and the bag shows them.
# random_walk_homing gets the 1.2 m arena, where D hears T within the 40 s: its tally must show
# it homing.
BEYOND = {
    "can": ([], None, None),
    "adaptive": (["populations=[12]", "controller.adaptive_window_s=3",
                  "controller.adaptive_dwell_s=2",
                  "controller.adaptive_sparse_below=0.05",
                  "controller.adaptive_dense_above=0.1"], Behaviour.CAN, None),
    "hoff_cardinality": (["populations=[9]", "seed=8"], Behaviour.BEACON, None),
    "random_walk_homing": (["arena.side_m=1.2"], None, "home"),
}


@pytest.mark.parametrize("algorithm", sorted(BEYOND))
def test_process_run_equals_in_process(tmp_path, algorithm: str) -> None:
    extra, shown, d_mode = BEYOND[algorithm]
    overrides = ["timing.time_limit_s=40", "seed=7", f"algorithms=[{algorithm}]", *extra]
    result = run(["--out", str(tmp_path / algorithm), "--quiet",
                  *[arg for o in overrides for arg in ("--set", o)]])
    assert result.returncode == 0, result.stderr
    (trial,) = trial_dirs(tmp_path / algorithm)
    poses = poses_from_bag(trial / "bag")
    data = json.loads((trial / "trial.json").read_text())
    assert data["algorithm"] == algorithm
    experiment = load_experiment(None, overrides)
    oracle = run_trial(experiment.world_params(), experiment.controller_params(algorithm),
                       roster_from_dicts(data["roster"]), data["seed"])
    assert oracle.outcome == data["outcome"] and oracle.ticks == data["ticks"]
    assert np.array_equal(oracle.poses, poses)
    assert data["crowding"] == oracle.crowding
    assert np.ptp(poses[:, 1, 0]) > 0.1  # D moved
    if shown is not None:
        behaviours = load_behaviours(trial / "bag", load_trajectory(trial / "bag"))
        assert (behaviours == shown).any()
    if d_mode is not None:
        assert data["crowding"]["d_mode_ticks"].get(d_mode, 0) > 0, data["crowding"]


def test_process_run_equals_in_process_with_the_epuck_irrb_medium(tmp_path) -> None:
    # The board's measured range model (medium.preset epuck_irrb) in a 1.2 m arena, where the
    # robots hear each other from the start (see SHORT_SETS).
    overrides = ["timing.time_limit_s=40", "seed=7", "arena.side_m=1.2",
                 "medium.preset=epuck_irrb"]
    result = run(["--out", str(tmp_path / "irrb"), "--quiet",
                  *[arg for o in overrides for arg in ("--set", o)]])
    assert result.returncode == 0, result.stderr
    (trial,) = trial_dirs(tmp_path / "irrb")
    poses = poses_from_bag(trial / "bag")
    data = json.loads((trial / "trial.json").read_text())
    experiment = load_experiment(None, overrides)
    assert experiment.world_params().medium.preset == "epuck_irrb"
    roster = roster_from_dicts(data["roster"])
    oracle = run_trial(experiment.world_params(), experiment.controller_params("cardinality"),
                       roster, data["seed"])
    assert oracle.outcome == data["outcome"] and oracle.ticks == data["ticks"]
    assert np.array_equal(oracle.poses, poses)
    # ... and the preset acted on this trial: the ideal medium goes another way.
    ideal = run_trial(dataclasses.replace(experiment.world_params(), medium=dataclasses.replace(
        experiment.world_params().medium, preset="none")),
        experiment.controller_params("cardinality"), roster, data["seed"],
        max_ticks=data["ticks"])
    assert not np.array_equal(ideal.poses[: len(poses)], poses[: len(ideal.poses)])


# --- interruption and failures ----------------------------------------------------------------

CRAWL = "controller.cruise_speed_mps=0.001"


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_interrupt_leaves_no_child_and_a_readable_bag(tmp_path, signum) -> None:
    out = tmp_path / "run"
    # 1 mm/s: D cannot reach T (2.4 m away) before the signal, however fast the machine.
    # No plots: drawing them after the stop is not what is tested, and costs seconds.
    proc = start(["--out", str(out), "--set", "timing.time_limit_s=3000", "--quiet",
                  "--no-plots", "--set", "algorithms=[random_walk]", "--set", CRAWL])
    try:
        trial = wait_for_first_tick(out, proc)
        # The signal comes once more than 10 ticks are in the bag on disk (asserted below).
        waits.wait_until(lambda: recorded_states(trial / "bag") > 10, 120,
                         "more than 10 /world/state in the bag", proc, poll_s=0.2)
        children = children_of(out)
        assert len(children) == 6 + 2  # the default population, world and recorder
        # Robots and recorder are SCHED_BATCH, so that they never preempt the world on wake-up.
        policies = {_kind(pid): os.sched_getscheduler(pid) for pid in children}
        assert policies == {"robot": os.SCHED_BATCH, "recorder": os.SCHED_BATCH,
                            "world": os.SCHED_OTHER}
    finally:
        # A bound a loaded machine cannot miss; how long a stop takes is bench/'s business.
        [(code, _, stderr)] = waits.stop_output(proc, signum, 120)
    assert code == 130, stderr
    wait_for_no_child(out, 10)
    data = json.loads((trial / "trial.json").read_text())
    assert data["outcome"] == "interrupted" and data["problems"] == ["aborted: interrupted"]
    # Every node stopped in order, by itself: none crashed or had to be killed (a teardown
    # that hung after the node's results were written is reported apart: tests/waits.py).
    assert waits.out_of_order_exits(data) == {}, data["teardown_hangs"]
    for log in (trial / "logs").glob("*.log"):
        assert "Traceback" not in log.read_text(), log
    ticks = [m.tick for m in read_topic(trial / "bag", "/world/state")]
    assert len(ticks) > 10 and ticks == list(range(len(ticks)))
    # The world said why it stopped (TrialEvent.msg's TRIAL_ABORTED, kind 5), the recorder
    # recorded it last, and the world's result file agrees with trial.json on the outcome.
    events = read_topic(trial / "bag", "/experiment/events")
    assert [e.kind for e in events] == [0, 5], events
    assert events[-1].detail == f"stopped by {signal.Signals.SIGINT.name}"  # the supervisor's
    world_result = json.loads((trial / "world_result.json").read_text())
    assert world_result["outcome"] == data["outcome"] == "interrupted"
    assert [e["kind"] for e in data["events"]] == ["TRIAL_STARTED", "TRIAL_ABORTED"]


def test_sigkilled_orchestrator_leaves_no_orphan(tmp_path) -> None:
    # No handler runs on SIGKILL: the children's PR_SET_PDEATHSIG is what ends them.
    out = tmp_path / "run"
    proc = start(["--out", str(out), "--set", "timing.time_limit_s=3000", "--quiet",
                  "--set", "algorithms=[random_walk]", "--set", CRAWL])
    try:
        trial = wait_for_first_tick(out, proc)
        assert len(children_of(out)) == 6 + 2  # robots (forked, adopted), world, recorder
        # The kill comes once the recorder has states on disk: the world logs tick 0 before it
        # publishes it, and a kill right after that log line found a bag with none.
        waits.wait_until(lambda: recorded_states(trial / "bag") > 0, 120,
                         "a /world/state in the bag", proc, poll_s=0.2)
    finally:
        waits.stop(proc, signal.SIGKILL, 10)
    wait_for_no_child(out, 15)
    # The recorder got SIGTERM from the kernel and closed its bag: it still decodes.
    ticks = [m.tick for m in read_topic(trial / "bag", "/world/state")]
    assert ticks and ticks == list(range(len(ticks)))


def test_killed_robot_is_reported_and_trial_ends_by_referee(tmp_path) -> None:
    out = tmp_path / "run"
    # Long enough that the robot is killed and declared unresponsive well before the end
    # (D crawls: at 1 mm/s it cannot reach T in 600 s), at whatever speed the machine runs.
    trial, victim = kill_during_trial(out, ["--set", "timing.time_limit_s=600"], "robot_03")
    data = json.loads((trial / "trial.json").read_text())
    robot3 = next(r for r in data["robots"] if r["id"] == 3)
    assert robot3["pid"] == victim and robot3["exited_early"] and robot3["exit_code"] == -9
    assert any("robot:3" in p and "exited" in p for p in data["problems"])
    assert data["unresponsive"] == [3]
    assert [e["robot_id"] for e in data["events"] if e["kind"] == "ROBOT_UNRESPONSIVE"] == [3]
    assert data["outcome"] in ("reached", "timeout")  # the referee ended it
    assert data["events"][-1]["kind"] in ("TARGET_REACHED", "TIMEOUT")


def test_parallel_trials_do_not_see_each_other(tmp_path) -> None:
    out = tmp_path / "run"
    result = run(["--out", str(out), "--jobs", "2", "--quiet", "--set", "populations=[3,5]",
                  "--set", "timing.time_limit_s=20", "--set", "algorithms=[random_walk]"])
    assert result.returncode == 0, result.stderr
    trials = trial_dirs(out)
    assert len(trials) == 2
    for trial in trials:
        data = json.loads((trial / "trial.json").read_text())
        ids = {r["id"] for r in data["robots"]}
        with AnyReader([trial / "bag"]) as reader:
            topics = {c.topic for c in reader.connections}
        namespaces = {t.split("/")[1] for t in topics if t.startswith("/robot_")}
        assert namespaces == {f"robot_{i:02d}" for i in ids}
        tx = read_topic(trial / "bag", "/swarm/tx")
        assert {m.sender_id for m in tx} == ids
        assert len(read_topic(trial / "bag", "/world/state")[0].robots) == len(ids)
        # Complete although two trials shared the CPUs: every answer the world stepped on
        # (ticks 0 .. ticks-1) is in the bag, from every robot.
        ticks = data["ticks"]
        for i in ids:
            assert {m.tick for m in tx if m.sender_id == i} >= set(range(ticks))
            stamps = {m.header.stamp.sec * 10**9 + m.header.stamp.nanosec
                      for m in read_topic(trial / "bag", f"/robot_{i:02d}/cmd_vel")}
            assert stamps >= {k * 100_000_000 for k in range(ticks)}


def test_no_record_runs_without_recorder_and_a_hopeless_d_times_out_on_the_tick(tmp_path):
    out = tmp_path / "run"
    limit_s = 10.0
    sets = [f"timing.time_limit_s={limit_s}", "algorithms=[can]"]
    result = run(["--out", str(out), "--quiet", "--no-record", "--no-plots",
                  *(arg for item in sets for arg in ("--set", item))])
    assert result.returncode == 0, result.stderr
    (trial,) = trial_dirs(out)
    data = json.loads((trial / "trial.json").read_text())
    # Not recorded: no recorder ran, no bag exists, and the run says so.
    assert {p["name"] for p in data["processes"]} == {"world"} | {
        f"robot:{r['id']}" for r in data["robots"]}
    assert data["recorded"] is False and data["bag"] is None
    assert not (trial / "bag").exists() and not list(out.rglob("*.mcap"))
    assert json.loads((out / "run.json").read_text())["record"] is False
    # D and T start in opposite corners: at top wheel speed D covers less than the gap to T
    # within the limit, so the trial times out, exactly on the limit's tick.
    experiment = load_experiment(None, sets)
    world = experiment.world_params()
    roster = roster_from_dicts(data["roster"])
    (t_pose,) = [r.pose for r in roster if r.role.name == "T"]
    (d_pose,) = [r.pose for r in roster if r.role.name == "D"]
    gap = math.hypot(t_pose.x_m - d_pose.x_m, t_pose.y_m - d_pose.y_m)
    assert world.robot.max_linear_mps * limit_s < (
        gap - 2 * world.robot.radius_m - world.timing.touch_margin_m)
    assert (data["outcome"], data["ticks"], data["time_to_target_s"]) == ("timeout", 100, None)
    assert data["events"][-1]["kind"] == "TIMEOUT" and data["events"][-1]["tick"] == 100
    oracle = run_trial(world, experiment.controller_params("can"), roster, data["seed"])
    assert (oracle.outcome, oracle.ticks) == ("timeout", 100)


def test_non_empty_out_exits_2_and_touches_nothing(tmp_path) -> None:
    out = tmp_path / "taken"
    out.mkdir()
    (out / "mine.txt").write_text("keep me")
    result = run(["--out", str(out), "--quiet"], timeout=60)
    assert result.returncode == 2, result.stdout + result.stderr
    errors = [line for line in result.stderr.splitlines() if "error" in line]
    assert len(errors) == 1 and "--out" in errors[0] and str(out) in errors[0], result.stderr
    assert [p.name for p in out.iterdir()] == ["mine.txt"]
    assert (out / "mine.txt").read_text() == "keep me"


def test_runtime_failure_exits_1(tmp_path) -> None:
    # A sweep to resume whose results cannot be written (a file stands where trials/ must
    # go): no trial can start and not even its failure can be recorded. That is the
    # orchestrator's own failure, not a trial outcome.
    out = tmp_path / "run"
    out.mkdir()
    (out / "config.yaml").write_text(yaml.safe_dump(load_experiment().resolved, sort_keys=False))
    (out / "run.json").write_text(json.dumps({"sessions": []}))
    (out / "trials").write_text("in the way")
    result = run(["--resume", str(out), "--quiet", "--no-plots"], timeout=120)
    assert result.returncode == 1, result.stdout + result.stderr
    assert "runtime failure" in result.stderr
    assert children_of(out) == []


# --- bad configuration ------------------------------------------------------------------------

BAD_CLI = [
    (["--set", "medium.ir_range_m=-1"], "medium.ir_range_m"),
    (["--set", "medium.nosuchkey=1"], "medium.nosuchkey"),
    (["--set", "populations=[1]"], "populations"),
    (["--set", "algorithms=[teleport]"], "algorithms.0"),
    (["--set", "timing.time_limit_s=abc"], "timing.time_limit_s"),
    (["--set", "arena.side_m=0.2"], "populations"),
    (["--config", "/nonexistent/exp.yaml"], "/nonexistent/exp.yaml"),
    (["--set", "noequals"], "noequals"),
    (["--jobs", "0"], "--jobs"),
    (["--rate", "-2"], "runtime.realtime_rate"),
    (["--live", "70000"], "runtime.live_port"),
    (["--live", "--backend", "inprocess"], "runtime.live_port"),
    (["--rate", "5", "--backend", "inprocess"], "runtime.realtime_rate"),  # as --live is
]


# A mistake made on the command line is named as it was made there, not blamed on the file.
FLAG_ERRORS = [
    (["--backend", "inprocess", "--live"], "config error: --live with --backend inprocess: "
                                           "runtime.live_port: "),
    (["--backend", "inprocess", "--rate", "5"], "config error: --rate 5 with --backend "
                                                "inprocess: runtime.realtime_rate: "),
    (["--live", "70000"], "config error: --live 70000: runtime.live_port: "),
    (["--rate", "-2"], "config error: --rate -2: runtime.realtime_rate: "),
    (["--set", "medium.ir_range_m=-1"], "config error: --set medium.ir_range_m=-1: "
                                        "medium.ir_range_m: "),
]


@pytest.mark.parametrize(("args", "named"), FLAG_ERRORS, ids=[" ".join(a) for a, _ in FLAG_ERRORS])
def test_an_error_from_a_flag_names_the_flag(tmp_path, args, named) -> None:
    result = run(["--out", str(tmp_path / "never"), *args], timeout=60)
    assert result.returncode == 2, result.stdout + result.stderr
    (line,) = [line for line in result.stderr.splitlines() if "error" in line]
    assert line.startswith(f"run_experiment.py: {named}") and "default.yaml" not in line, line


@pytest.mark.parametrize(("args", "key"), BAD_CLI, ids=[k for _, k in BAD_CLI])
def test_bad_config_exits_2_naming_the_key_and_starts_nothing(tmp_path, args, key) -> None:
    out = tmp_path / "never"
    result = run(["--out", str(out), *args], timeout=60)
    assert result.returncode == 2, result.stdout + result.stderr
    # One line says what is wrong and names the key (argparse puts its usage lines above it).
    errors = [line for line in result.stderr.splitlines() if "error" in line]
    assert len(errors) == 1 and key in errors[0], result.stderr
    assert not out.exists()
