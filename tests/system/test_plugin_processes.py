"""An installed algorithm plugin (examples/swarm_nav_example_plugin, gradient_follower) runs as
real robot_node processes, its parameters in their params file, bit for bit as in-process."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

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
