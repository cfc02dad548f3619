"""Real runs for the swarm-nav tool tests, made once per test session with run_experiment.py.

The test modules share them through `cached()` (this module is imported once per session), so
the suite pays for each run once, whichever module asks first.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
SWARM_NAV = Path(sys.executable).with_name("swarm-nav")

# A small sweep with bags: two algorithms, populations 4 and 6, two arrangements, two repeats,
# in a 1 m arena so that most trials end within the 30 s limit and some do not.
SWEEP_OVERRIDES = (
    "algorithms=[can,cardinality]", "populations=[4,6]", "placement.arrangements=[0,1]",
    "repeats=2", "arena.side_m=1.0", "timing.time_limit_s=30",
)

_CACHE: dict[str, object] = {}


def cached(key: str, make: Callable[[], object]) -> object:
    if key not in _CACHE:
        _CACHE[key] = make()
    return _CACHE[key]


def tool_env(tmp: Path) -> dict[str, str]:
    env = dict(os.environ)
    env["ROS_LOG_DIR"] = str(tmp / "ros_log")  # never ~/.ros
    env["PYTHONUNBUFFERED"] = "1"
    return env


def default_sigint() -> None:
    """In the child: SIGINT as Python expects it, even if this test run was started with it
    ignored (a background job), so Ctrl-C behaviour is what is tested."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def swarm_nav(args: list[str], env: dict[str, str], timeout: float = 120.0
              ) -> subprocess.CompletedProcess:
    return subprocess.run([str(SWARM_NAV), *args], cwd=REPO, env=env, capture_output=True,
                          text=True, timeout=timeout)


def swarm_nav_bg(args: list[str], env: dict[str, str]) -> subprocess.Popen:
    return subprocess.Popen([str(SWARM_NAV), *args], cwd=REPO, env=env, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            preexec_fn=default_sigint)


def run_experiment(out: Path, overrides: tuple[str, ...], *extra: str,
                   timeout_s: float = 600.0) -> Path:
    argv = [sys.executable, str(REPO / "run_experiment.py"), "--out", str(out), "--quiet",
            *extra]
    for item in overrides:
        argv += ["--set", item]
    done = subprocess.run(argv, cwd=REPO, capture_output=True, text=True, timeout=timeout_s)
    assert done.returncode == 0, done.stdout + done.stderr
    return out


def sweep_run(factory: pytest.TempPathFactory) -> Path:
    """RUN_DIR of the recorded sweep (16 trials, 2 at a time)."""
    return cached("sweep", lambda: run_experiment(
        factory.mktemp("sweep") / "run", SWEEP_OVERRIDES, "--jobs", "2"))


def trials(run_dir: Path) -> list[dict]:
    return [json.loads(p.read_text()) for p in sorted(run_dir.glob("trials/*/trial.json"))]


def complete_trial(run_dir: Path, outcome: str) -> dict:
    """A trial with `outcome` whose bag holds every /world/state (trial.json then has D's path
    length): the recorder can miss messages under load, a picture with holes proves less."""
    found = [t for t in trials(run_dir)
             if t["outcome"] == outcome and t["d_path_length_m"] is not None]
    assert found, f"no {outcome} trial with a complete bag in {run_dir}"
    return found[0]
