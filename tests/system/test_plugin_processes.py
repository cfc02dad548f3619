"""An installed algorithm plugin (examples/swarm_nav_example_plugin, gradient_follower) runs as
real robot_node processes, its parameters in their params file, bit for bit as in-process."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[2]
SETS = ("populations=[3,4]", "arena.side_m=1.0", "timing.time_limit_s=40",
        "algorithms=[gradient_follower]", "placement.arrangements=[0]",
        "plugins.gradient_follower.heading_gain=4")


def test_plugin_trials_run_as_processes_and_agree_with_in_process(tmp_path: Path) -> None:
    out = tmp_path / "run"
    args = [sys.executable, str(REPO / "run_experiment.py"), "--out", str(out), "--backend",
            "inprocess", "--verify", "2", "--no-record", "--quiet", "--no-plots"]
    for item in SETS:
        args += ["--set", item]
    result = subprocess.run(args, capture_output=True, text=True, timeout=900, cwd=REPO)
    assert result.returncode == 0, result.stderr
    report = json.loads((out / "verify.json").read_text())
    assert report["agree"] is True and report["checked"] == 2, report
    for check in report["trials"]:
        assert check["first_differing_tick"] is None
        process_dir = out / "verify" / check["trial_id"]
        trial = json.loads((process_dir / "trial.json").read_text())
        assert trial["backend"] == "processes" and trial["algorithm"] == "gradient_follower"
        # The robot nodes got the algorithm and its parameters through their params file.
        params = (process_dir / "params.yaml").read_text()
        assert "algorithm: gradient_follower" in params
        assert '"heading_gain":4.0' in params


def robot_node(ros_env: dict[str, str], tmp_path: Path,
               controller: dict) -> subprocess.CompletedProcess:
    # A params file, as the orchestrator writes one (processes.write_params_file).
    params = tmp_path / "params.yaml"
    params.write_text(yaml.safe_dump(
        {"/**": {"ros__parameters": {"role": "D", "controller": controller}}}))
    args = [sys.executable, "-m", "swarm_nav.nodes.robot_node", "--ros-args", "--params-file",
            str(params)]
    return subprocess.run(args, capture_output=True, text=True, timeout=120, env=ros_env)


def test_robot_node_refuses_an_unknown_algorithm_or_bad_plugin_parameters(
        ros_env, tmp_path: Path) -> None:
    unknown = robot_node(ros_env, tmp_path, {"algorithm": "no_such_algorithm"})
    assert unknown.returncode == 2, unknown.stderr
    assert "controller.algorithm: unknown algorithm 'no_such_algorithm'" in unknown.stderr
    bad = robot_node(ros_env, tmp_path, {"algorithm": "gradient_follower",
                                         "plugin_params": '{"speed": 1}'})
    assert bad.returncode == 2, bad.stderr
    assert "swarm_nav_example_plugin" in bad.stderr and "speed" in bad.stderr
