"""The warm robot launcher: forked robots become this process's own children (adopted), carry
their robot's name, write their own logs, and report their exit codes like Popen children."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest
import waits

from swarm_nav.experiment import supervisor

REPO = Path(__file__).resolve().parents[2]


def _ppid(pid: int) -> int:
    return int(Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[1])


def test_forked_robots_are_adopted_named_and_reaped(tmp_path, ros_env) -> None:
    requests = [
        # a bad role: robot_node says why and exits 2, from inside the forked process
        {"name": "robot:7", "robot_id": 7, "role": "X", "log_path": tmp_path / "robot_07.log",
         "argv": ["--ros-args", "-p", "robot_id:=7", "-p", "role:=X"]},
        # a good one: waits for subscribers that never come, until we stop it
        {"name": "robot:8", "robot_id": 8, "role": "F", "log_path": tmp_path / "robot_08.log",
         "argv": ["--ros-args", "-r", "__ns:=/robot_08", "-p", "robot_id:=8", "-p", "role:=F",
                  "-p", f"summary_file:={tmp_path / 'robot_08.json'}"]},
    ]
    bad, good = supervisor.spawn_robots(requests, ros_env, tmp_path / "launcher.log",
                                        str(tmp_path), sched_batch=True)
    try:
        assert [c.name for c in (bad, good)] == ["robot:7", "robot:8"]
        assert bad.popen.wait(timeout=30) == 2
        assert "role" in (tmp_path / "robot_07.log").read_text()
        assert good.alive() and _ppid(good.pid) == os.getpid()  # adopted: ours to wait for
        assert Path(f"/proc/{good.pid}/comm").read_text().strip() == "robot_08"
        assert str(tmp_path) in Path(f"/proc/{good.pid}/cmdline").read_text()
        assert os.sched_getscheduler(good.pid) == os.SCHED_BATCH
        assert supervisor.stop([good], timeout_s=10) == []
        assert good.returncode == 0
        summary = json.loads((tmp_path / "robot_08.json").read_text())
        assert summary["robot_id"] == 8 and summary["ticks"] == 0
    finally:
        for c in (bad, good):
            if c.alive():
                os.kill(c.pid, signal.SIGKILL)
                c.popen.wait(timeout=10)


def test_adopted_process_poll_and_wait_behave_like_popen() -> None:
    # A plain child stands in for an adopted one: waitpid works on both alike. It exits 5 when
    # its stdin closes, so it is still running for the first two checks however slow we are.
    proc = subprocess.Popen([sys.executable, "-c", "import sys; sys.stdin.read(); sys.exit(5)"],
                            stdin=subprocess.PIPE)
    adopted = supervisor.AdoptedProcess(proc.pid)
    assert adopted.poll() is None
    with pytest.raises(subprocess.TimeoutExpired):
        adopted.wait(timeout=0.05)
    proc.stdin.close()
    assert adopted.wait(timeout=10) == 5 and adopted.poll() == 5
    killed = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    adopted = supervisor.AdoptedProcess(killed.pid)
    os.kill(killed.pid, signal.SIGKILL)
    assert adopted.wait(timeout=10) == -signal.SIGKILL
    assert supervisor.AdoptedProcess(os.getpid()).poll() == -255  # never ours to wait for


def test_exec_launch_still_runs_a_trial(tmp_path) -> None:
    result = subprocess.run(
        [sys.executable, str(REPO / "run_experiment.py"), "--out", str(tmp_path / "run"),
         "--quiet", "--no-plots", "--set", "runtime.robot_launch=exec",
         "--set", "timing.time_limit_s=5", "--set", "populations=[3]",
         "--set", "algorithms=[can]"], capture_output=True, text=True, timeout=600, cwd=REPO)
    assert result.returncode == 0, result.stderr
    (trial,) = (tmp_path / "run" / "trials").iterdir()
    data = json.loads((trial / "trial.json").read_text())
    assert data["problems"] == [] and data["ticks"] == 50
    assert waits.out_of_order_exits(data) == {}
    assert not (trial / "logs" / "launcher.log").exists()  # every robot was its own exec


def test_a_launcher_that_fails_raises_and_names_its_log(tmp_path, ros_env) -> None:
    # A launcher that dies before it forks (here: at interpreter start-up, through a
    # sitecustomize that only the launcher trips over) starts no robot, and the error says where
    # to look.
    hooks = tmp_path / "hooks"
    hooks.mkdir()
    (hooks / "sitecustomize.py").write_text(
        "import sys\n"
        "if 'swarm_nav.experiment.launcher' in ' '.join(sys.orig_argv):\n"
        "    raise SystemExit('launcher broken on purpose')\n")
    env = dict(ros_env, PYTHONPATH=str(hooks))
    request = {"name": "robot:1", "robot_id": 1, "role": "F", "log_path": tmp_path / "r.log",
               "argv": ["--ros-args", "-p", "robot_id:=1"]}
    with pytest.raises(supervisor.LaunchError) as failure:
        supervisor.spawn_robots([request], env, tmp_path / "launcher.log", str(tmp_path))
    assert failure.value.children == []
    assert str(tmp_path / "launcher.log") in str(failure.value)
    assert "broken on purpose" in (tmp_path / "launcher.log").read_text()
