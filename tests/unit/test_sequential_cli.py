"""run_experiment.py --until-decided: the sequential study as the orchestrator runs it, in-process
on a tiny world (four robots in a 1 m arena: milliseconds a trial). The decisions themselves are
tested in test_sequential.py; here: the batches, the state in the run directory, --resume and
the usage errors."""

from __future__ import annotations

import csv
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from swarm_nav.core.provenance import sources_digest
from swarm_nav.experiment.sweep import WALL_TIME_FIELDS

ROOT = Path(__file__).resolve().parents[2]
TINY = ["--backend", "inprocess", "--set", "populations=[4]", "--set", "arena.side_m=1.0",
        "--set", "timing.time_limit_s=60", "--set", "algorithms=[can,cardinality]",
        "--set", "placement.arrangements=[0,1]", "--no-record", "--no-plots", "--quiet"]


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(ROOT / "run_experiment.py"), *args],
                          capture_output=True, text=True, timeout=300, cwd=ROOT)


def summary(out: Path) -> list[dict]:
    with open(out / "summary.csv", newline="") as fh:
        return [{k: v for k, v in r.items() if k not in WALL_TIME_FIELDS}
                for r in csv.DictReader(fh)]


@pytest.fixture(scope="module")
def study(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("seq") / "run"
    done = run(*TINY, "--out", str(out), "--until-decided", "--max-pairs", "12", "--looks", "2")
    assert done.returncode == 0, done.stderr
    return out


def test_a_sequential_study_runs_in_batches_to_its_looks(study) -> None:
    state = json.loads((study / "sequential.json").read_text())
    assert state["design"] == {"max_pairs": 12, "looks": 2, "step": 2, "look_pairs": [6, 12]}
    assert state["rules"] == "v2"
    # 6 pairs at look 1 are below the 10 a test needs: the population runs on to 12 and
    # ends undecided there
    (pop,) = state["populations"]
    assert (pop["population"], pop["pairs"], pop["looks_done"], pop["running"]) == (
        4, 12, 2, False)
    assert state["done"] and pop["verdict"] == "inconclusive"
    assert json.loads((study / "run.json").read_text())["sequential"]["max_pairs"] == 12
    rows = summary(study)
    assert len(rows) == 24 and {r["repeat"] for r in rows} == {str(k) for k in range(6)}


def resumed_without(study: Path, tmp_path: Path, never_ran) -> Path:
    """A copy of the finished study without the trials `never_ran(trial directory name)` picks,
    resumed: it must end with the uninterrupted study's trials and plan."""
    copy = tmp_path / "run"
    shutil.copytree(study, copy)
    for trial in (copy / "trials").iterdir():
        if never_ran(trial.name):
            shutil.rmtree(trial)
    resumed = run("--resume", str(copy), "--quiet", "--no-plots")
    assert resumed.returncode == 0, resumed.stderr
    assert summary(copy) == summary(study)
    assert json.loads((copy / "sequential.json").read_text()) == json.loads(
        (study / "sequential.json").read_text())
    return copy


def repeat_of(trial: str) -> int:
    return int(trial.split("-r")[1])


def test_resume_continues_from_the_trials_and_gives_the_same_study(study, tmp_path) -> None:
    # the second batch never ran
    copy = resumed_without(study, tmp_path, lambda trial: repeat_of(trial) >= 3)
    # a finished study resumed runs nothing more
    again = run("--resume", str(copy), "--quiet", "--no-plots")
    assert again.returncode == 0 and summary(copy) == summary(study)
    sessions = json.loads((copy / "run.json").read_text())["sessions"]
    assert [s["results"] for s in sessions[-2:]] == [24, 24]


def test_a_resume_in_the_middle_of_a_batch_finishes_that_batch(study, tmp_path) -> None:
    """A session stopped half-way through the second batch: arrangement 0 ran its repeats 3-5,
    arrangement 1 none of them. The resumed study ends with the same trials and plan as the
    uninterrupted one (not with a third batch on top of the half-run one)."""
    resumed_without(study, tmp_path, lambda trial: repeat_of(trial) >= 3 and "-a01-" in trial)


def test_usage_errors_exit_2_naming_the_flag(study, tmp_path) -> None:
    bad = run(*TINY, "--max-pairs", "10")
    assert bad.returncode == 2 and "--until-decided" in bad.stderr
    bad = run(*TINY, "--out", str(tmp_path / "a"), "--until-decided")
    assert bad.returncode == 2 and "--max-pairs" in bad.stderr
    bad = run(*TINY, "--out", str(tmp_path / "b"), "--until-decided", "--max-pairs", "10",
              "--set", "algorithms=[can,random_walk]")
    assert bad.returncode == 2 and "cardinality" in bad.stderr and "algorithms" in bad.stderr
    assert not (tmp_path / "b").exists()
    bad = run("--resume", str(study), "--until-decided", "--max-pairs", "20")
    assert bad.returncode == 2 and "--max-pairs 12" in bad.stderr


def tree(path: Path) -> dict[str, tuple[int, int]]:
    return {str(p.relative_to(path)): (p.stat().st_size, p.stat().st_mtime_ns)
            for p in sorted(path.rglob("*")) if p.is_file()}


def test_check_validates_a_resume_and_writes_nothing(study, tmp_path) -> None:
    """--check on a finished study: its saved design is read back and printed, nothing in the
    directory changes; with a design that differs from the saved one it exits 2 like a run."""
    before = tree(study)
    done = run("--resume", str(study), "--check")
    assert done.returncode == 0, done.stderr
    assert "--max-pairs 12 --looks 2" in done.stdout and "nothing run" in done.stdout
    assert tree(study) == before
    bad = run("--resume", str(study), "--until-decided", "--max-pairs", "20", "--check")
    assert bad.returncode == 2 and "--max-pairs 12" in bad.stderr
    fresh = run(*TINY, "--out", str(tmp_path / "new"), "--until-decided", "--max-pairs", "12",
                "--check")
    assert fresh.returncode == 0 and "at most 24 trial(s)" in fresh.stdout, fresh.stderr
    assert not (tmp_path / "new").exists()


# What code that computes other trajectories is, for this test: every robot driven 1 % slower
# (through the world's one drive entry, looked up on the class at each call). Imported at
# start-up by the interpreter, as sitecustomize, in the resuming process only.
SLOWER = '''
from swarm_nav.world import physics

_drive = physics.ArenaPhysics.drive


def drive(self, linear_mps, angular_radps):
    return _drive(self, linear_mps * 0.99, angular_radps)


physics.ArenaPhysics.drive = drive
'''


def test_a_resume_by_code_with_other_trajectories_exits_2_and_changes_nothing(
        study, tmp_path) -> None:
    """A run continued in a later session, perhaps on another machine, must be continued by code
    that computes the trajectories its trials were computed with: --resume runs its shortest
    finished trial again first, and code that drives the robots differently exits 2 naming
    that trial, before it adds a trial or a session. The unchanged code resumes (above)."""
    copy = tmp_path / "run"
    shutil.copytree(study, copy)
    for trial in (copy / "trials").iterdir():
        if int(trial.name.split("-r")[1]) >= 3:
            shutil.rmtree(trial)
    # The run's sessions were on another machine (run.json records each session's platform):
    # the refusal says so.
    run_json = json.loads((copy / "run.json").read_text())
    assert run_json["sessions"][0]["platform"]["numpy"] == np.__version__
    assert run_json["sessions"][0]["code"]["sources"] == sources_digest()
    run_json["sessions"][0]["platform"] = {"machine": "elsewhere", "numpy": "0.0"}
    # ... and by other code (run.json records each session's): the refusal names it.
    run_json["sessions"][0]["code"] = {"version": "0.0", "sources": "f" * 64,
                                       "git": {"commit": "abcdef0" + "0" * 33, "dirty": True}}
    (copy / "run.json").write_text(json.dumps(run_json))
    before = tree(copy)
    finished = [json.loads((t / "trial.json").read_text()) for t in (copy / "trials").iterdir()]
    shortest = min(finished, key=lambda r: (r["ticks"], r["trial_id"]))
    (tmp_path / "code").mkdir()
    (tmp_path / "code" / "sitecustomize.py").write_text(SLOWER)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(tmp_path / "code"), *filter(None, [os.environ.get("PYTHONPATH")])])}
    bad = subprocess.run([sys.executable, str(ROOT / "run_experiment.py"), "--resume", str(copy),
                          "--quiet", "--no-plots"], capture_output=True, text=True, timeout=300,
                         cwd=ROOT, env=env)
    assert bad.returncode == 2, bad.stderr
    assert f"does not reproduce {copy}'s trial {shortest['trial_id']}" in bad.stderr
    assert f"ticks {shortest['ticks']} -> " in bad.stderr
    assert "the run's sessions ran on {'machine': 'elsewhere'" in bad.stderr, bad.stderr
    assert "the run's sessions ran code abcdef0+changes (ffffffffffff), this one runs " in (
        bad.stderr)
    assert "this one runs on {'machine': " in bad.stderr
    assert tree(copy) == before
