"""Sweeps at scale, end to end: the in-process backend against real ROS processes, --verify,
Ctrl-C then --resume in both backends, and a real Dask scheduler with two real workers."""

from __future__ import annotations

import csv
import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from mcap.reader import make_reader
from waits import stop, wait_until

from swarm_nav import testhold
from swarm_nav.experiment import verify
from swarm_nav.experiment.config import load_experiment
from swarm_nav.experiment.sweep import WALL_TIME_FIELDS, trial_specs

REPO = Path(__file__).resolve().parents[2]
RUN = [sys.executable, str(REPO / "run_experiment.py"), "--quiet", "--no-plots"]
DASK = str(Path(sys.executable).with_name("dask"))
SWARM_NAV = str(Path(sys.executable).with_name("swarm-nav"))

# Short trials of 3 and 4 robots in a 1 m arena (most reach T within the 40 s limit).
SMALL = ("populations=[3,4]", "arena.side_m=1.0", "timing.time_limit_s=40",
         "algorithms=[can,cardinality]", "placement.arrangements=[0]")
# The tick a held trial waits at (swarm_nav/testhold.py): every trial interrupted or killed
# below lasts longer, so each of them is held, mid-trial, until the test lets it go on.
HOLD_AT = 100
HELD = {**os.environ, testhold.ENV: str(HOLD_AT)}


def sets(overrides) -> list[str]:
    return [arg for item in overrides for arg in ("--set", item)]


def run(args: list[str], timeout: float = 900) -> subprocess.CompletedProcess:
    return subprocess.run([*RUN, *args], capture_output=True, text=True, timeout=timeout,
                          cwd=REPO)


def start(args: list[str], env: dict[str, str] | None = None) -> subprocess.Popen:
    return subprocess.Popen([*RUN, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, cwd=REPO, env=env)


def rows(run_dir: Path, drop=WALL_TIME_FIELDS) -> list[dict]:
    with open(run_dir / "summary.csv") as fh:
        return [{k: v for k, v in r.items() if k not in drop} for r in csv.DictReader(fh)]


def states(bag: Path) -> list[bytes]:
    with open(bag / "bag_0.mcap", "rb") as fh:
        return [m.data for _, _, m in make_reader(fh).iter_messages(topics=["/world/state"])]


def state_digests(run_dir: Path) -> dict[str, str]:
    return {d.name: hashlib.sha256(b"".join(states(d / "bag"))).hexdigest()
            for d in sorted((run_dir / "trials").iterdir())}


def trial(run_dir: Path, trial_id: str) -> dict:
    return json.loads((run_dir / "trials" / trial_id / "trial.json").read_text())


def held(run_dir: Path, trial_id: str) -> dict | None:
    """The held.json of a trial waiting at HOLD_AT ({"tick", "pid"}), or None."""
    try:
        return json.loads((run_dir / "trials" / trial_id / testhold.MARKER).read_text())
    except (OSError, ValueError):
        return None


def release(run_dir: Path, trial_id: str) -> None:
    (run_dir / "trials" / trial_id / testhold.MARKER).unlink()


def done(run_dir: Path, trial_id: str) -> bool:
    return (run_dir / "trials" / trial_id / "trial.json").exists()


def trial_ids(overrides) -> list[str]:
    """In the order the sweep starts them."""
    return [s.trial_id for s in trial_specs(load_experiment(None, list(overrides)))]


def ticks_of(run_dir: Path) -> dict[str, int]:
    return {r["trial_id"]: int(r["ticks"]) for r in rows(run_dir)}


# --- the in-process backend against the ROS run ------------------------------------------------

@pytest.fixture(scope="module")
def default_runs(tmp_path_factory) -> dict[str, Path]:
    """The default trial, recorded, once on each backend."""
    base = tmp_path_factory.mktemp("default")
    out = {}
    for backend in ("processes", "inprocess"):
        result = run(["--out", str(base / backend), "--backend", backend])
        assert result.returncode == 0, result.stderr
        out[backend] = base / backend
    return out


def test_inprocess_bag_world_state_is_byte_identical_to_the_ros_run(default_runs):
    (trial_id,) = [d.name for d in (default_runs["processes"] / "trials").iterdir()]
    ros, ours = (default_runs[b] / "trials" / trial_id / "bag" for b in ("processes",
                                                                          "inprocess"))
    ros_states = states(ros)
    assert len(ros_states) > 100 and states(ours) == ros_states
    a, b = (trial(default_runs[k], trial_id) for k in ("processes", "inprocess"))
    assert (a["backend"], b["backend"]) == ("processes", "inprocess")
    for key in ("outcome", "ticks", "time_to_target_s", "sim_duration_s", "d_path_length_m",
                "events", "roster"):
        assert a[key] == b[key], key
    # Same summary rows but for the machine's numbers and the backend column.
    assert rows(default_runs["processes"], (*WALL_TIME_FIELDS, "backend")) == rows(
        default_runs["inprocess"], (*WALL_TIME_FIELDS, "backend"))


def test_the_tools_read_an_inprocess_bag(default_runs):
    (bag,) = (default_runs["inprocess"] / "trials").glob("*/bag")
    env = {**os.environ, "ROS_LOG_DIR": str(bag.parent / "ros_log")}
    info = subprocess.run([SWARM_NAV, "bag", "info", str(bag)], capture_output=True,
                          text=True, env=env, timeout=120)
    assert info.returncode == 0 and "/world/state" in info.stdout, info.stderr
    check = subprocess.run([SWARM_NAV, "metrics", str(bag), "--check"], capture_output=True,
                           text=True, env=env, timeout=120)
    assert check.returncode == 0, check.stdout + check.stderr
    picture = bag.parent / "again.png"
    render = subprocess.run([SWARM_NAV, "render", str(bag), "-o", str(picture)],
                            capture_output=True, text=True, env=env, timeout=120)
    assert render.returncode == 0 and picture.stat().st_size > 10_000, render.stderr


VERIFY = ["--backend", "inprocess", "--verify", "1", "--no-record", *sets(SMALL)]


@pytest.fixture(scope="module")
def verified(tmp_path_factory) -> tuple[Path, subprocess.CompletedProcess]:
    """An in-process sweep with --verify 1, uninterrupted: its directory and its run."""
    out = tmp_path_factory.mktemp("verified") / "run"
    result = run(["--out", str(out), *VERIFY])
    assert result.returncode == 0, result.stderr
    return out, result


def verdict(run_dir: Path) -> tuple:
    """What a verify.json says, less where its process run was written."""
    report = json.loads((run_dir / "verify.json").read_text())
    trials = [{k: v for k, v in c.items() if k != "process_trial_dir"} for c in report["trials"]]
    return report["agree"], report["checked"], report["sampled"], trials


def test_verify_runs_a_sample_as_processes_and_agrees(verified):
    out, result = verified
    report = json.loads((out / "verify.json").read_text())
    assert report["agree"] is True and report["checked"] == 1, report
    (check,) = report["trials"]
    assert check["first_differing_tick"] is None
    # It really ran as processes: a world, robots and a recorder, and a bag.
    process_trial = json.loads((out / "verify" / check["trial_id"] / "trial.json").read_text())
    assert process_trial["backend"] == "processes" and process_trial["ros_domain_id"]
    assert {p["name"] for p in process_trial["processes"]} >= {"world", "recorder"}
    assert "all agree" in result.stderr
    # The verify phase says what it does, trial by trial (after the sweep's bar is full).
    assert f"verify 1/1: {check['trial_id']}: running it as processes" in result.stderr
    assert f"verify 1/1: {check['trial_id']}: agrees" in result.stderr


def test_interrupted_verify_has_no_verdict_and_resumes_to_the_uninterrupted_one(verified,
                                                                                tmp_path):
    """Ctrl-C while the sampled trial runs as processes: nothing was checked, so no agreement
    is claimed; --resume runs that trial again from the start (not into the bag the interrupt
    cut short) and gives the uninterrupted run's verdict."""
    out = tmp_path / "run"
    proc = start(["--out", str(out), *VERIFY])
    try:
        wait_until(lambda: list(out.glob("verify/*/running.json")), 600,
                   "the verify phase's process run", proc=proc)
    finally:
        (code,) = stop(proc, signal.SIGINT, timeout_s=120)
    stderr = proc.stderr.read()
    assert code == 130, stderr
    agree, checked, sampled, _ = verdict(out)
    assert (agree, checked, len(sampled)) == (None, 0, 1)
    assert "all agree" not in stderr and "no verdict" in stderr, stderr
    (cut,) = (out / "verify").iterdir()
    assert json.loads((cut / "trial.json").read_text())["outcome"] == "interrupted"
    resumed = run(["--resume", str(out)])
    assert resumed.returncode == 0, resumed.stderr
    assert verdict(out) == verdict(verified[0])
    assert "all agree" in resumed.stderr and "bag already exists" not in resumed.stderr
    again = json.loads((cut / "trial.json").read_text())
    assert again["outcome"] != "interrupted" and not again["unresponsive"], again


def test_resume_of_a_finished_verify_keeps_its_process_run(verified, tmp_path):
    """A finished verify is not run again on --resume: the process run is reused as it is
    (the in-process side, which is cheap, runs again) and the verdict is the same."""
    out = tmp_path / "run"
    shutil.copytree(verified[0], out)
    (process_dir,) = (out / "verify").iterdir()
    before = {p: p.stat().st_mtime_ns for p in process_dir.rglob("*")}
    resumed = run(["--resume", str(out)])
    assert resumed.returncode == 0, resumed.stderr
    assert verdict(out) == verdict(verified[0])
    assert "all agree" in resumed.stderr
    assert "the process run an earlier session finished" in resumed.stderr, resumed.stderr
    assert "running it as processes" not in resumed.stderr
    assert {p: p.stat().st_mtime_ns for p in process_dir.rglob("*")} == before


def test_a_finished_sequential_study_resumed_verifies_what_earlier_sessions_ran(tmp_path):
    """--resume of a sequential study that had reached its stopping rule runs no trial; its
    verify sample is drawn from the trials earlier sessions ran, as the finished session drew
    it (it used to look their specs up among this session's trials, none, and exit 1 on a
    KeyError), and the process run that session made is reused."""
    out = tmp_path / "run"
    first = run(["--out", str(out), *VERIFY, "--until-decided", "--max-pairs", "4",
                 "--looks", "1"])
    assert first.returncode == 0, first.stderr
    finished = verdict(out)
    assert finished[0] is True, finished
    resumed = run(["--resume", str(out)])
    assert resumed.returncode == 0, resumed.stderr
    assert "sequential (done" in resumed.stderr, resumed.stderr
    assert verdict(out) == finished
    assert "the process run an earlier session finished" in resumed.stderr, resumed.stderr
    sessions = json.loads((out / "run.json").read_text())["sessions"]
    assert [s["exit_code"] for s in sessions] == [0, 0]
    assert sessions[0]["results"] == sessions[1]["results"] > 0


def test_verify_reports_the_first_differing_tick(default_runs):
    """compare() against a process run of another trial: the same roster, another seed."""
    (trial_dir,) = (default_runs["processes"] / "trials").iterdir()
    experiment = load_experiment(None, ["seed=2"])
    (other,) = trial_specs(experiment)
    check = verify.compare(other, trial(default_runs["processes"], trial_dir.name),
                           trial_dir / "bag")
    assert not check["agree"]
    assert check["first_differing_tick"] is not None and check["first_differing_tick"] > 0
    assert any("/world/state differs from tick" in d for d in check["differences"])


# --- Ctrl-C, then --resume ---------------------------------------------------------------------

def test_interrupted_inprocess_sweep_resumes_to_the_same_summary(tmp_path):
    """Two trials at a time, each held at HOLD_AT: the first is let go and finishes, the third
    starts in its slot; Ctrl-C while the second and third are held. Only those two are
    interrupted, the fourth never started, and --resume keeps the first as it is."""
    first, second, third, fourth = trial_ids(SMALL)
    whole = tmp_path / "whole"
    assert run(["--out", str(whole), "--backend", "inprocess", "--jobs", "2", "--no-record",
                *sets(SMALL)]).returncode == 0
    assert min(ticks_of(whole).values()) > HOLD_AT  # so every trial is held
    out = tmp_path / "cut"
    proc = start(["--out", str(out), "--backend", "inprocess", "--jobs", "2", "--no-record",
                  *sets(SMALL)], env=HELD)
    try:
        wait_until(lambda: held(out, first) and held(out, second), 300, "two trials held",
                   proc=proc)
        release(out, first)
        wait_until(lambda: held(out, third), 300, "the third trial held", proc=proc)
        assert done(out, first) and not done(out, second)
    finally:
        (code,) = stop(proc, signal.SIGINT, timeout_s=120)
    assert code == 130, proc.stderr.read()
    assert held(out, second)["tick"] == held(out, third)["tick"] == HOLD_AT
    outcomes = {r["trial_id"]: r["outcome"] for r in rows(out)}
    expected = {r["trial_id"]: r["outcome"] for r in rows(whole)}
    assert outcomes == {first: expected[first], second: "interrupted", third: "interrupted"}
    assert fourth in expected
    assert "interrupted: not counted" in (out / "summary.txt").read_text()
    kept = (out / "trials" / first / "trial.json").read_bytes()
    resumed = run(["--resume", str(out), "--jobs", "2"])  # not held
    assert resumed.returncode == 0, resumed.stderr
    assert rows(out) == rows(whole)
    assert (out / "trials" / first / "trial.json").read_bytes() == kept  # not run again
    sessions = json.loads((out / "run.json").read_text())["sessions"]
    assert [s["exit_code"] for s in sessions] == [130, 0]


def test_interrupted_process_sweep_resumes_to_the_inprocess_summary(tmp_path):
    """The resumed process sweep equals an uninterrupted sweep of the same config; the
    uninterrupted one runs in-process, so this also checks the backends agree. Each world is
    held at HOLD_AT: the first is let go, Ctrl-C while the second is held."""
    overrides = (*SMALL, "algorithms=[cardinality]")
    first, second = trial_ids(overrides)
    whole = tmp_path / "whole"
    assert run(["--out", str(whole), "--backend", "inprocess", "--no-record",
                *sets(overrides)]).returncode == 0
    assert min(ticks_of(whole).values()) > HOLD_AT
    out = tmp_path / "cut"
    proc = start(["--out", str(out), "--no-record", *sets(overrides)], env=HELD)
    try:
        wait_until(lambda: held(out, first), 300, "the first world held", proc=proc)
        release(out, first)
        wait_until(lambda: held(out, second), 300, "the second world held", proc=proc)
        assert done(out, first)
    finally:
        (code,) = stop(proc, signal.SIGINT, timeout_s=120)
    assert code == 130, proc.stderr.read()
    outcomes = {r["trial_id"]: r["outcome"] for r in rows(out)}
    assert outcomes == {first: trial(whole, first)["outcome"], second: "interrupted"}
    kept = (out / "trials" / first / "trial.json").read_bytes()
    resumed = run(["--resume", str(out)])
    assert resumed.returncode == 0, resumed.stderr
    # Across backends, also without `problems` (a process run may report trouble of its own
    # machine, such as a world or robot killed at the shutdown timeout, that changes nothing
    # the trial measured).
    drop = (*WALL_TIME_FIELDS, "backend", "problems")
    assert rows(out, drop) == rows(whole, drop)
    assert (out / "trials" / first / "trial.json").read_bytes() == kept


def test_resume_refuses_a_changed_config_and_a_directory_without_a_sweep(tmp_path):
    out = tmp_path / "run"
    assert run(["--out", str(out), "--backend", "inprocess", "--no-record",
                *sets(SMALL)]).returncode == 0
    before = {p: p.stat().st_mtime_ns for p in out.rglob("*")}
    changed = run(["--resume", str(out), "--set", "medium.ir_range_m=0.3"])
    assert changed.returncode == 2 and "medium.ir_range_m" in changed.stderr
    assert {p: p.stat().st_mtime_ns for p in out.rglob("*")} == before  # nothing written
    same = run(["--resume", str(out), "--backend", "inprocess"])  # the same value: fine
    assert same.returncode == 0, same.stderr
    empty = run(["--resume", str(tmp_path / "empty")])
    assert empty.returncode == 2 and "holds no sweep" in empty.stderr


# --- a Dask cluster: a real scheduler and two real workers on 127.0.0.1 ------------------------

def _start(argv, log: Path, env: dict[str, str] | None = None) -> subprocess.Popen:
    with open(log, "w") as fh:  # the child keeps its own copy of the descriptor
        return subprocess.Popen(argv, stdout=fh, stderr=subprocess.STDOUT, cwd=REPO,
                                start_new_session=True, env=env)


def _stop(procs) -> None:
    for p in procs:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGTERM)
    for p in procs:
        try:
            p.wait(timeout=20)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait()


def _start_scheduler(base: Path) -> tuple[list[subprocess.Popen], str]:
    """`dask scheduler` on 127.0.0.1 (a free port): its process and its address."""
    scheduler_file = base / "scheduler.json"
    procs = [_start([DASK, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                     "--scheduler-file", str(scheduler_file)], base / "scheduler.log")]

    def address() -> str | None:
        # The scheduler creates the file and then writes it: it may exist and still be empty
        # or half-written (seen once, under load); wait for a whole document with the address.
        try:
            return json.loads(scheduler_file.read_text()).get("address")
        except (OSError, ValueError):
            return None

    try:
        found = wait_until(address, 120, "the scheduler's address file", proc=procs[0])
    except AssertionError:
        _stop(procs)
        raise AssertionError((base / "scheduler.log").read_text()) from None
    return procs, found


def _start_workers(procs: list[subprocess.Popen], address: str, base: Path,
                   env: dict[str, str] | None = None) -> None:
    """Two `dask worker` processes (one thread each), appended to `procs` as they start."""
    for i in range(2):
        procs.append(_start(
            [DASK, "worker", address, "--nthreads", "1", "--name", f"w{i}",
             "--no-dashboard", "--local-directory", str(base / f"w{i}")],
            base / f"worker{i}.log", env))
    from distributed import Client

    with Client(address, timeout="60s") as client:
        client.wait_for_workers(2, timeout=120)


@pytest.fixture(scope="module")
def dask_cluster(tmp_path_factory):
    """`dask scheduler` and two `dask worker` processes (one thread each) on 127.0.0.1."""
    base = tmp_path_factory.mktemp("dask")
    procs, address = _start_scheduler(base)
    try:
        _start_workers(procs, address, base)
        yield address
    finally:
        _stop(procs)


def test_cluster_sweep_equals_a_local_sweep_in_both_backends(dask_cluster, default_runs,
                                                             tmp_path):
    local = tmp_path / "local"
    on_cluster = tmp_path / "cluster"
    assert run(["--out", str(local), "--backend", "inprocess", *sets(SMALL)]).returncode == 0
    result = run(["--out", str(on_cluster), "--backend", "inprocess", "--cluster",
                  dask_cluster, *sets(SMALL)])
    assert result.returncode == 0, result.stderr
    assert rows(on_cluster) == rows(local)
    assert state_digests(on_cluster) == state_digests(local)
    assert json.loads((on_cluster / "run.json").read_text())["sessions"][0]["cluster"] == \
        dask_cluster
    # A process-backend trial on a worker: its own ROS domain, the same states as locally.
    procs = tmp_path / "processes"
    result = run(["--out", str(procs), "--cluster", dask_cluster])
    assert result.returncode == 0, result.stderr
    assert state_digests(procs) == state_digests(default_runs["processes"])
    (data,) = [trial(procs, d.name) for d in (procs / "trials").iterdir()]
    assert data["backend"] == "processes" and data["ros_domain_id"]


def test_a_worker_that_dies_mid_trial_has_its_trial_rerun(tmp_path):
    """A cluster of its own, whose workers hold every trial at HOLD_AT: the worker holding the
    trial is killed there, mid-trial; the trial's second run is held too, then let go."""
    base = tmp_path / "dask"
    base.mkdir()
    cluster, address = _start_scheduler(base)
    # One long trial (random walk, 3000 s limit: seconds of CPU in-process).
    overrides = ("populations=[6]", "algorithms=[random_walk]", "timing.time_limit_s=3000",
                 "controller.cruise_speed_mps=0.001", "placement.arrangements=[0]")
    (trial_id,) = trial_ids(overrides)
    out = tmp_path / "run"
    proc = None
    try:
        _start_workers(cluster, address, base, env=HELD)
        proc = start(["--out", str(out), "--backend", "inprocess", "--no-record", "--cluster",
                      address, *sets(overrides)])
        first = wait_until(lambda: held(out, trial_id), 300, "the trial held", proc=proc)
        victim = first["pid"]  # the worker process running the trial
        attempt = json.loads((out / "trials" / trial_id / "attempt.json").read_text())
        assert attempt["pid"] == victim
        os.kill(victim, signal.SIGKILL)
        wait_until(lambda: (held(out, trial_id) or {}).get("pid") not in (None, victim), 300,
                   "the trial held again by another worker process", proc=proc)
        release(out, trial_id)
        proc.wait(timeout=600)
    finally:
        if proc is not None:
            stop(proc, signal.SIGINT, timeout_s=60)
        _stop(cluster)
    assert proc.returncode == 0, proc.stderr.read()
    data = trial(out, trial_id)
    assert [d["pid"] for d in data["worker_deaths"]] == [victim]
    assert data["outcome"] == "timeout" and data["ticks"] == 30000


def test_cluster_that_does_not_answer_exits_2_and_writes_nothing(tmp_path):
    out = tmp_path / "run"
    started = time.monotonic()
    result = run(["--out", str(out), "--cluster", "tcp://127.0.0.1:9"], timeout=120)
    assert result.returncode == 2
    lines = [line for line in result.stderr.splitlines() if "error" in line]
    assert len(lines) == 1 and "tcp://127.0.0.1:9" in lines[0], result.stderr
    assert not out.exists()
    assert time.monotonic() - started < 100  # the 10 s connect limit, not a hang


def test_a_cluster_address_that_is_not_one_is_named_as_such(tmp_path):
    out = tmp_path / "run"
    result = run(["--out", str(out), "--cluster", "foo"], timeout=120)
    assert result.returncode == 2
    (line,) = [line for line in result.stderr.splitlines() if "error" in line]
    # Refused at once: no claim of a 10 s wait for an answer that was never asked for.
    assert "--cluster foo: not a scheduler address" in line and "within" not in line, line
    assert not out.exists()


def test_a_worker_that_cannot_write_the_output_dir_is_named(tmp_path):
    """A worker whose view of the filesystem lacks the output directory (a private mount
    namespace with an empty tmpfs over it: what a worker on another host without the shared
    filesystem sees) makes the sweep stop before it starts."""
    probe = subprocess.run(["unshare", "--mount", "--propagation", "private", "true"],
                           capture_output=True)
    if probe.returncode != 0:
        pytest.skip(f"cannot create a mount namespace here: {probe.stderr.decode().strip()}")
    hidden = tmp_path / "shared"
    hidden.mkdir()
    base = tmp_path / "dask"
    base.mkdir()
    procs, address = _start_scheduler(base)
    try:
        procs.append(_start(
            ["unshare", "--mount", "--propagation", "private", "sh", "-c",
             f"mount -t tmpfs tmpfs {hidden} && exec {DASK} worker {address} --nthreads 1 "
             f"--no-dashboard --local-directory {base / 'w'}"], base / "worker.log"))
        from distributed import Client

        with Client(address, timeout="60s") as client:
            client.wait_for_workers(1, timeout=120)
        out = hidden / "run"
        result = run(["--out", str(out), "--cluster", address, "--backend", "inprocess"],
                     timeout=300)
        assert result.returncode == 2, result.stdout + result.stderr
        lines = [line for line in result.stderr.splitlines() if "error" in line]
        assert len(lines) == 1 and str(out) in lines[0] and "host" in lines[0], result.stderr
        assert not out.exists()
    finally:
        _stop(procs)
