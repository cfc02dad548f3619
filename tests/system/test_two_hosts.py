"""A lockstep trial across two "hosts": two network namespaces joined by a veth pair, the world
and the recorder in one, the six robots in the other, DDS discovery and data over UDP between
them (runtime.discovery: network with initial peers). The trajectory is the one-host trajectory
(the in-process oracle's, which the one-host ROS run equals: test_orchestrator.py).

Needs root and iproute2; where network namespaces cannot be made the test is SKIPPED and says
why. Only addresses inside the two namespaces are used (10.231.0.1 and 10.231.0.2)."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import waits
from rosbags.highlevel import AnyReader

from swarm_nav.core.params import ControllerParams, TimingParams, WorldParams
from swarm_nav.core.roster import roster_from_dicts
from swarm_nav.experiment import supervisor
from swarm_nav.experiment.domains import isolated_ros_env, write_network_profile
from swarm_nav.experiment.inprocess import run_trial
from swarm_nav.experiment.processes import write_params_file
from swarm_nav.experiment.trial import RuntimeOptions, TrialSpec

TAG = f"{os.getpid() % 100000}"
WORLD_NS, ROBOTS_NS = f"swn-world-{TAG}", f"swn-robots-{TAG}"
WORLD_IF, ROBOTS_IF = f"swnw{TAG}", f"swnr{TAG}"
WORLD_ADDR, ROBOTS_ADDR = "10.231.0.1", "10.231.0.2"

ROSTER = roster_from_dicts([
    {"id": 0, "role": "T", "x": 0.5, "y": 0.5, "theta": 0.0},
    {"id": 1, "role": "D", "x": -0.2, "y": 0.1, "theta": 3.0},
    {"id": 2, "role": "F", "x": 0.1, "y": 0.3, "theta": 0.0},
    {"id": 3, "role": "F", "x": -0.6, "y": 0.6, "theta": 1.0},
    {"id": 4, "role": "F", "x": 0.6, "y": -0.6, "theta": 2.0},
    {"id": 5, "role": "F", "x": -0.1, "y": -0.3, "theta": 0.5},
])


def _ip(*args: str) -> None:
    subprocess.run(["ip", *args], check=True, capture_output=True, text=True, timeout=10)


@pytest.fixture
def two_hosts():
    if os.geteuid() != 0:
        pytest.skip("network namespaces need root (ip netns add): not root here")
    if shutil.which("ip") is None:
        pytest.skip("iproute2 (`ip`) is not installed")
    made: list[str] = []
    try:
        try:
            for ns in (WORLD_NS, ROBOTS_NS):
                _ip("netns", "add", ns)
                made.append(ns)
            _ip("link", "add", WORLD_IF, "type", "veth", "peer", "name", ROBOTS_IF)
            for ns, dev, addr in ((WORLD_NS, WORLD_IF, WORLD_ADDR),
                                  (ROBOTS_NS, ROBOTS_IF, ROBOTS_ADDR)):
                _ip("link", "set", dev, "netns", ns)
                _ip("-n", ns, "addr", "add", f"{addr}/24", "dev", dev)
                _ip("-n", ns, "link", "set", dev, "up")
                _ip("-n", ns, "link", "set", "lo", "up")
        except subprocess.CalledProcessError as exc:
            pytest.skip(f"cannot create network namespaces here: {exc.stderr.strip()}")
        yield
    finally:  # whatever happened: no namespace or interface is left behind
        subprocess.run(["ip", "link", "del", WORLD_IF], capture_output=True)
        for ns in made:
            subprocess.run(["ip", "netns", "del", ns], capture_output=True)


def _in(ns: str, module: str, params: Path, *extra: str) -> list[str]:
    return ["ip", "netns", "exec", ns, sys.executable, "-m", f"swarm_nav.nodes.{module}",
            "--ros-args", "--params-file", str(params), *extra]


def _net_ns(pid: int) -> str:
    return os.readlink(f"/proc/{pid}/ns/net")


def _execed(pid: int, module: str) -> bool:
    """Is `pid` (started as `ip netns exec NS python -m MODULE`) python already? `ip` execs it
    only after it has entered the namespace, so from then on /proc shows the final one."""
    try:
        argv = Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0")
    except OSError:
        return False
    return [a.decode() for a in argv[:3]] == [sys.executable, "-m", f"swarm_nav.nodes.{module}"]


def test_lockstep_trial_across_two_network_namespaces_equals_one_host(
        two_hosts, ros_domain, tmp_path: Path) -> None:
    world = WorldParams(timing=TimingParams(time_limit_s=15.0))
    spec = TrialSpec("two-hosts", "cardinality", 6, 0, 0, 5, ROSTER, world, ControllerParams())
    options = RuntimeOptions(discovery="network", initial_peers=(WORLD_ADDR, ROBOTS_ADDR))
    params = write_params_file(spec, tmp_path, options)
    profile = write_network_profile(tmp_path / "fastdds_network.xml", options.initial_peers)
    env = isolated_ros_env(ros_domain.domain_id, network_profile=profile)
    env["ROS_LOG_DIR"] = str(tmp_path / "logs" / "ros")
    logs = tmp_path / "logs"
    children = []
    try:
        children.append(supervisor.spawn(
            "recorder", _in(WORLD_NS, "recorder_node", params), env, logs / "recorder.log"))
        world_proc = supervisor.spawn("world", _in(WORLD_NS, "world_node", params), env,
                                      logs / "world.log")
        children.append(world_proc)
        robots = [supervisor.spawn(
            f"robot:{r.robot_id}", _in(
                ROBOTS_NS, "robot_node", params, "-r", f"__ns:=/robot_{r.robot_id:02d}",
                "-p", f"robot_id:={r.robot_id}", "-p", f"role:={r.role.name}"),
            env, logs / f"robot_{r.robot_id:02d}.log") for r in ROSTER]
        children += robots
        for child, module in ((world_proc, "world_node"), (robots[0], "robot_node")):
            waits.wait_until(lambda c=child, m=module: _execed(c.pid, m), 60,
                             f"{child.name}: `ip netns exec` running python", child.popen)
        assert _net_ns(world_proc.pid) != _net_ns(robots[0].pid) != _net_ns(os.getpid())
        waits.wait_until(lambda: not world_proc.alive(), 150, "the world finishing")
    finally:
        supervisor.stop_in_order(children, 10.0)
    for log in logs.glob("*.log"):  # the profile was read (a bad one falls back to defaults)
        assert "XMLPARSER" not in log.read_text(errors="replace"), log
    result = json.loads((tmp_path / "world_result.json").read_text())
    assert world_proc.returncode == 0, (logs / "world.log").read_text()[-2000:]
    assert result["unresponsive"] == [], result["events"]  # every robot was heard, every tick
    oracle = run_trial(world, spec.controller, ROSTER, spec.seed)
    assert (result["outcome"], result["ticks"]) == (oracle.outcome, oracle.ticks)
    with AnyReader([tmp_path / "bag"]) as reader:
        conns = [c for c in reader.connections if c.topic == "/world/state"]
        states = [reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages(conns)]
    assert [s.tick for s in states] == list(range(oracle.ticks + 1))
    poses = np.array([[(r.pose.x, r.pose.y, r.pose.theta) for r in s.robots] for s in states])
    assert np.array_equal(poses, oracle.poses)  # bit for bit, as on one host
    assert np.ptp(poses[:, 1, 0]) > 0.05  # D moved
