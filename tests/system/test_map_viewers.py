"""/map for a Foxglove viewer that arrives late, live and in a replay.

The world publishes /map once, at the start, transient local: ROS hands it to a subscriber that
joins later, and Foxglove, which a user opens whenever they like, expects the same of a
WebSocket server. Both servers (the live bridge of `run_experiment.py --live` and `swarm-nav bag
replay --foxglove`) latch a transient-local topic (nodes/foxglove_ws.py Viewers): a client that
subscribes after /map went out still receives it, with its original log time.

Each test makes a first client receive /map (so the server has certainly sent it) before a
second client subscribes; the second must then receive the same bytes at the same log time:
the map file's grid as the world encodes it (in the replay: the /map the bag recorded).
Neither test races the trial or the replay: the trial cannot end by itself in less than 15 s
of wall time (paced at rate 1, it starts D and T in opposite corners 2.4 m apart and D drives
at most 0.129 m/s) and is stopped with Ctrl-C once the clients are done; the replay of 5 s of
sim time at rate 0.05 lasts 100 s and is stopped the same way.
"""

from __future__ import annotations

import asyncio
import json
import subprocess
import sys
from pathlib import Path

import waits
from foxglove_client import connect, free_port, handshake, messages, subscribe
from mcap.reader import make_reader
from tools_runs import REPO, default_sigint, swarm_nav_bg, tool_env

from swarm_nav.core.rosmap import load_map
from swarm_nav.record.mapgrid import encode_occupancy_grid

MAP_RUN = ["--config", "config/maps/run_cluttered.yaml", "--set", "algorithms=[can]",
           "--set", "populations=[3]", "--set", "repeats=1",
           "--set", "placement.arrangements=[0]", "--set", "runtime.record=true"]


def run_experiment(out: Path, *extra: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, str(REPO / "run_experiment.py"), "--out", str(out), "--quiet",
         "--no-plots", *MAP_RUN, *extra],
        cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        preexec_fn=default_sigint)


def recorded_map(run_dir: Path) -> tuple[Path, bytes]:
    (bag,) = run_dir.glob("trials/*/bag")
    with open(bag / "bag_0.mcap", "rb") as fh:
        (data,) = [m.data for _, _, m in make_reader(fh).iter_messages(topics=["/map"])]
    return bag, data


async def first_then_late(port: int) -> tuple[tuple[int, bytes], tuple[int, bytes]]:
    """/map as a first client receives it, then as a second client that subscribes only after
    the first has it."""
    first = await connect(port)
    _, channels = await handshake(first, {"/map"})
    map_id = channels["/map"]["id"]
    await subscribe(first, {1: map_id})
    (early,) = await messages(first, 1, 1)
    late_client = await connect(port)
    _, late_channels = await handshake(late_client, {"/map"})
    assert late_channels["/map"]["schemaName"] == "nav_msgs/msg/OccupancyGrid"
    await subscribe(late_client, {2: late_channels["/map"]["id"]})
    (late,) = await messages(late_client, 2, 1)
    await late_client.close()
    await first.close()
    return early, late


def test_a_late_live_viewer_still_gets_the_map(tmp_path) -> None:
    out = tmp_path / "live"
    port = free_port()
    proc = run_experiment(out, "--backend", "processes", "--live", str(port), "--rate", "1",
                          "--set", "timing.time_limit_s=600")
    try:
        early, late = asyncio.run(first_then_late(port))
    finally:
        [(code, _, stderr)] = waits.stop_output(proc, timeout_s=120)
    assert code == 130, stderr[-3000:]  # stopped by the Ctrl-C above, as the test meant
    assert late == early
    # What Foxglove got is the world's /map: the map file's grid, as the world node encodes it.
    # (Not the bag's: Ctrl-C may come before the recorder has been handed the transient-local
    # message; test_map_runs.py checks what a bag records.)
    assert early[1] == encode_occupancy_grid(load_map(REPO / "config" / "maps" / "cluttered.yaml"))
    (trial_json,) = out.glob("trials/*/trial.json")
    assert waits.out_of_order_exits(json.loads(trial_json.read_text())) == {}


def test_a_late_replay_viewer_still_gets_the_map(tmp_path) -> None:
    out = tmp_path / "run"
    made = run_experiment(out, "--backend", "inprocess", "--set", "timing.time_limit_s=5")
    _, stderr = made.communicate(timeout=300)
    assert made.returncode == 0, stderr[-3000:]
    bag, data = recorded_map(out)
    port = free_port()
    replay = swarm_nav_bg(["bag", "replay", str(bag), "--foxglove", str(port), "--rate", "0.05",
                           "--delay", "0.2"], tool_env(tmp_path))
    try:
        early, late = asyncio.run(first_then_late(port))
    finally:
        [(code, stdout, stderr)] = waits.stop_output(replay)
    assert code == 0 and "replay: interrupted" in stdout, stderr
    assert late == early
    assert early[1] == data
