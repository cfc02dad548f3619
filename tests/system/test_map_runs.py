"""A map's arena end to end: the cluttered example run in-process and, through --verify, as real
ROS processes; the two agree tick for tick and both bags hold the same /map, once, transient
local (the world node's publication, as the recorder received it)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from mcap.reader import make_reader

REPO = Path(__file__).resolve().parents[2]
RUN = [sys.executable, str(REPO / "run_experiment.py"), "--quiet", "--no-plots"]


def map_messages(bag: Path) -> tuple[list[bytes], str]:
    with open(bag / "bag_0.mcap", "rb") as fh:
        reader = make_reader(fh)
        channels = [c for c in reader.get_summary().channels.values() if c.topic == "/map"]
        data = [m.data for _, _, m in reader.iter_messages(topics=["/map"])]
    return data, channels[0].metadata.get("offered_qos_profiles", "") if channels else ""


def test_the_cluttered_arena_agrees_across_backends_and_records_its_map(tmp_path):
    out = tmp_path / "run"
    sets = ["algorithms=[can]", "populations=[5]", "repeats=1", "placement.arrangements=[0]",
            "timing.time_limit_s=30", "runtime.record=true"]
    result = subprocess.run(
        [*RUN, "--config", "config/maps/run_cluttered.yaml", "--out", str(out),
         "--backend", "inprocess", "--verify", "1",
         *[arg for s in sets for arg in ("--set", s)]],
        capture_output=True, text=True, timeout=600, cwd=REPO)
    assert result.returncode == 0, result.stderr[-2000:]
    report = json.loads((out / "verify.json").read_text())
    (check,) = report["trials"]
    assert check["agree"], check
    trial_id = check["trial_id"]
    inprocess, inprocess_qos = map_messages(out / "trials" / trial_id / "bag")
    processes, processes_qos = map_messages(out / "verify" / trial_id / "bag")
    assert len(inprocess) == 1 and inprocess == processes
    assert "transient_local" in inprocess_qos and "transient_local" in processes_qos
