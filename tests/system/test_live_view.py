"""The live view with a real WebSocket client: run_experiment.py --live serves a running trial to
Foxglove through the bridge node (foxglove-sdk), and `swarm-nav bag replay --foxglove` a bag.

The client (foxglove_client.py) is the `websockets` package speaking the SDK's
`foxglove.sdk.v1` subprotocol, as Foxglove does; the tests decode what it receives with the
project's own CDR codec. Misbehaving clients (garbage, an abrupt disconnect mid-stream, a
subscription to a channel that does not exist) must not disturb the trial: the paced lockstep
trial ends as it would have, and its /world/state stream is identical, byte for byte, to the
same trial run without --live and unpaced.
"""

from __future__ import annotations

import asyncio
import contextlib
import hashlib
import json
import signal
import socket
import subprocess
import sys
from pathlib import Path

import pytest
import waits
from foxglove_client import TIME, connect, free_port, handshake, messages, subscribe
from tools_runs import REPO, default_sigint, swarm_nav, swarm_nav_bg, tool_env

from swarm_nav.record import cdr
from swarm_nav.record.reader import read_bag

# A 6-robot trial D cannot finish: 4 m arena (D needs > 41 s to cross it), 15 s of sim time.
# --rate 4 paces it to about 4 s of wall time, long enough for the clients below.
OVERRIDES = ("arena.side_m=4.0", "timing.time_limit_s=15")
RATE = 4.0
PERIOD_S = 0.1


def experiment(out: Path, *extra: str) -> subprocess.Popen:
    argv = [sys.executable, str(REPO / "run_experiment.py"), "--out", str(out), "--quiet",
            "--no-plots", *extra]
    for item in OVERRIDES:
        argv += ["--set", item]
    return subprocess.Popen(argv, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, preexec_fn=default_sigint)


@contextlib.contextmanager
def reaped(proc: subprocess.Popen):
    """`proc`, stopped on the way out if a failed test left it running."""
    try:
        yield proc
    finally:
        if proc.poll() is None:
            waits.stop_output(proc)


def world_states(bag: Path) -> list[tuple[int, bytes]]:
    return [(m.log_time_ns, m.data) for m in read_bag(bag, topics={"/world/state"})]


def digest(payloads) -> str:
    h = hashlib.sha256()
    for data in payloads:
        h.update(data)
    return h.hexdigest()


# --- the tests' use of it ---------------------------------------------------------------------

async def watch_live_trial(port: int) -> dict:
    wanted = {"/world/state", "/world/markers", "/swarm/tx", "/clock", "/experiment/events"}
    ws = await connect(port)
    info, channels = await handshake(ws, wanted)
    # Misbehaving clients, while the trial runs and the good client is connected.
    rude = await connect(port)
    await rude.send("this is not JSON")
    await rude.send(b"\xff\x00garbage")
    await rude.send(json.dumps({"op": "no-such-op"}))
    await subscribe(rude, {7: 987654321})  # a channel that does not exist
    await handshake(rude, {"/world/state"})
    await subscribe(rude, {1: channels["/world/state"]["id"], 2: channels["/swarm/tx"]["id"]})
    await messages(rude, 1, 3)
    rude.transport.abort()  # gone mid-stream: no close handshake
    # The good client, after all that.
    await subscribe(ws, {1: channels["/world/state"]["id"]})
    states = await messages(ws, 1, 10)
    saw_time = False
    with contextlib.suppress(asyncio.TimeoutError):
        while not saw_time:
            frame = await asyncio.wait_for(ws.recv(), 5)
            saw_time = isinstance(frame, bytes) and frame[0] == TIME
    await ws.close()
    return {"info": info, "channels": channels, "states": states, "saw_time": saw_time}


# --- the tests --------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """The same trial unpaced without --live, and paced (--rate 4) with --live and clients."""
    base = tmp_path_factory.mktemp("live_view")
    plain = experiment(base / "plain")
    _, stderr = plain.communicate(timeout=300)
    assert plain.returncode == 0, stderr
    port = free_port()
    with reaped(experiment(base / "live", "--live", str(port), "--rate", str(RATE))) as live:
        running = waits.wait_until(
            lambda: next(iter((base / "live").glob("trials/*/running.json")), None), 60,
            lambda: "running.json" + (f" ({live.stderr.read()})" if live.poll() is not None
                                      else ""), live, poll_s=0.1)
        env_line = swarm_nav(["env", "--trial", str(base / "live")], tool_env(base))
        watched = asyncio.run(watch_live_trial(port))
        _, stderr = live.communicate(timeout=300)
    assert live.returncode == 0, stderr
    return {"base": base, "port": port, "watched": watched, "stderr": stderr,
            "running": json.loads(running.read_text()) if running.exists() else None,
            "env": env_line}


def trial(run_dir: Path) -> tuple[Path, dict]:
    (trial_json,) = run_dir.glob("trials/*/trial.json")
    return trial_json.parent, json.loads(trial_json.read_text())


def test_a_client_reads_the_live_trial(runs) -> None:
    watched = runs["watched"]
    assert watched["info"]["op"] == "serverInfo" and "time" in watched["info"]["capabilities"]
    state = watched["channels"]["/world/state"]
    assert state["encoding"] == "cdr" and state["schemaName"] == "swarm_nav_msgs/msg/WorldState"
    assert state["schemaEncoding"] == "ros2msg"
    assert state["schema"].startswith("# Ground truth of the whole arena")
    assert "MSG: swarm_nav_msgs/RobotState" in state["schema"]
    assert watched["channels"]["/world/markers"]["schemaName"] == \
        "visualization_msgs/msg/MarkerArray"
    # Decoded with the project's codec: consecutive ticks, six robots, stamped in sim time.
    snapshots = [cdr.decode_world_state(data, PERIOD_S) for _, data in watched["states"]]
    ticks = [s.tick for s in snapshots]
    assert ticks == list(range(ticks[0], ticks[0] + len(ticks)))
    assert all(len(s.robots) == 6 for s in snapshots)
    assert all(abs(r.pose.x_m) < 2.0 and abs(r.pose.y_m) < 2.0
               for s in snapshots for r in s.robots)
    # Logged at the bridge's newest /clock: sim time (not wall time), within a few ticks.
    log_times = [log_time for log_time, _ in watched["states"]]
    assert log_times == sorted(log_times)
    assert all(abs(log_time - k * PERIOD_S * 1e9) <= 1e9 for log_time, k in zip(
        log_times, ticks, strict=True))
    assert watched["saw_time"]
    # The very bytes the recorder wrote for those ticks: raw CDR, no conversion.
    trial_dir, _ = trial(runs["base"] / "live")
    recorded = {cdr.decode_world_state(data, PERIOD_S).tick: data
                for _, data in world_states(trial_dir / "bag")}
    assert all(recorded[s.tick] == data for s, (_, data) in zip(snapshots, watched["states"],
                                                                 strict=True))


def test_live_and_paced_trial_equals_the_plain_one(runs) -> None:
    plain_dir, plain = trial(runs["base"] / "plain")
    live_dir, live = trial(runs["base"] / "live")
    assert live["outcome"] == plain["outcome"] == "timeout"
    assert live["ticks"] == plain["ticks"] == 150
    assert live["problems"] == [] and plain["problems"] == []
    assert "foxglove" in {p["name"] for p in live["processes"]}
    assert waits.out_of_order_exits(live) == {}
    a, b = world_states(plain_dir / "bag"), world_states(live_dir / "bag")
    assert len(a) == len(b) == 151  # ticks 0..150, none missed
    assert digest(d for _, d in a) == digest(d for _, d in b)
    # Paced: tick k is not published before k * 0.1 s / rate after tick 0, so the last paced
    # tick (149) came at least 3.725 s after tick 0 (a bound the pacing guarantees; no speed
    # is checked).
    assert live["wall_run_s"] >= 149 * PERIOD_S / RATE
    assert f"live: Foxglove WebSocket on ws://localhost:{runs['port']}" in runs["stderr"]


def test_env_prints_the_running_trials_exports(runs, tmp_path) -> None:
    done = runs["env"]
    assert done.returncode == 0, done.stderr
    domain = runs["running"]["ros_domain_id"] if runs["running"] else None
    _, live = trial(runs["base"] / "live")
    assert done.stdout.startswith(f"export ROS_DOMAIN_ID={live['ros_domain_id']} "
                                  f"ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST AMENT_PREFIX_PATH=")
    assert domain in (None, live["ros_domain_id"])
    finished = swarm_nav(["env", "--trial", str(runs["base"] / "live")], tool_env(tmp_path))
    assert finished.returncode == 2 and "no running trial" in finished.stderr


async def _replay_client(port: int, count: int) -> tuple[dict, list[tuple[int, bytes]]]:
    ws = await connect(port)
    _, channels = await handshake(ws, {"/world/state"})
    await subscribe(ws, {3: channels["/world/state"]["id"]})
    got = await messages(ws, 3, count)
    await ws.close()
    return channels, got


def test_bag_replay_serves_the_bag_to_a_client(runs, tmp_path) -> None:
    trial_dir, _ = trial(runs["base"] / "plain")
    recorded = world_states(trial_dir / "bag")
    port = free_port()
    argv = ["bag", "replay", str(trial_dir / "bag"), "--foxglove", str(port),
            "--topics", "/world/state", "--delay", "0.2", "--rate", "4"]
    with reaped(swarm_nav_bg(argv, tool_env(tmp_path))) as proc:
        channels, got = asyncio.run(_replay_client(port, len(recorded)))
        stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 0, stderr
    assert channels["/world/state"]["schemaName"] == "swarm_nav_msgs/msg/WorldState"
    assert got == recorded  # every message, in order, at its recorded log time
    assert f"replayed {len(recorded)} messages" in stdout


def test_bridge_alone_refuses_a_taken_port_and_stops_cleanly_on_ctrl_c(ros_env, tmp_path) -> None:
    port = free_port()
    argv = [sys.executable, "-m", "swarm_nav.nodes.foxglove_bridge_node", "--ros-args",
            "-p", f"port:={port}"]
    with reaped(subprocess.Popen(argv, env=ros_env, stdout=subprocess.PIPE,
                                 stderr=subprocess.PIPE, text=True,
                                 preexec_fn=default_sigint)) as first:

        async def serving() -> dict:
            ws = await connect(port)
            info = json.loads(await asyncio.wait_for(ws.recv(), 30))
            await ws.close()
            return info

        assert asyncio.run(serving())["op"] == "serverInfo"
        second = subprocess.run(argv, env=ros_env, capture_output=True, text=True, timeout=60)
        assert second.returncode == 2
        assert f"cannot serve Foxglove WebSocket on 127.0.0.1:{port}" in second.stderr
        [(code, stdout, stderr)] = waits.stop_output(first, signal.SIGINT, 30)
    assert code == 0, stderr
    assert "foxglove_bridge: forwarded" in stdout


def test_live_port_in_use_exits_2_before_anything_starts(tmp_path) -> None:
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        done = subprocess.run([sys.executable, str(REPO / "run_experiment.py"), "--out",
                               str(tmp_path / "never"), "--live", str(port)], cwd=REPO,
                              capture_output=True, text=True, timeout=120)
    assert done.returncode == 2
    assert f"runtime.live_port: {port} is in use" in done.stderr
    assert not (tmp_path / "never").exists()
