"""runtime.world / emulate / discovery / initial_peers: validated, and what they make a trial do."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
import yaml

from swarm_nav.core.params import ControllerParams, WorldParams
from swarm_nav.core.roster import roster_from_dicts
from swarm_nav.experiment.config import ConfigError, load_experiment
from swarm_nav.experiment.domains import isolated_ros_env, write_network_profile
from swarm_nav.experiment.processes import write_params_file
from swarm_nav.experiment.trial import RuntimeOptions, TrialSpec

BAD = [
    (["runtime.emulate=epuck_ros2"], "runtime.emulate", "realtime"),
    (["runtime.world=none"], "runtime.world", "realtime"),
    (["runtime.mode=realtime", "runtime.world=none", "runtime.emulate=epuck_ros2"],
     "runtime.emulate", "nothing to emulate"),
    (["runtime.emulate=webots"], "runtime.emulate", "epuck_ros2"),
    (["runtime.backend=inprocess", "runtime.discovery=network"], "runtime.discovery",
     "backend processes"),
    (["runtime.backend=inprocess", "runtime.mode=realtime", "runtime.emulate=epuck_ros2"],
     "runtime.emulate", "backend processes"),
    (["runtime.discovery=lan"], "runtime.discovery", "network"),
    (["runtime.initial_peers=[10.231.0.1]"], "runtime.initial_peers", "discovery network"),
    (["runtime.discovery=network", "runtime.initial_peers=[10.231.0.300]"],
     "runtime.initial_peers", "IPv4"),
]


@pytest.mark.parametrize(("overrides", "key", "allowed"), BAD, ids=[b[1] for b in BAD])
def test_bad_runtime_keys_are_named(overrides: list[str], key: str, allowed: str) -> None:
    with pytest.raises(ConfigError) as info:
        load_experiment(None, overrides)
    message = str(info.value)
    assert "\n" not in message and f": {key}" in message and allowed in message, message


def _spec() -> TrialSpec:
    roster = roster_from_dicts([{"id": 0, "role": "T", "x": 0.5, "y": 0.5, "theta": 0.0},
                                {"id": 1, "role": "D", "x": -0.5, "y": -0.5, "theta": 0.0}])
    return TrialSpec("t", "cardinality", 2, 0, 0, 3, roster, WorldParams(), ControllerParams())


def test_emulation_reaches_the_world_and_the_bridges_params(tmp_path: Path) -> None:
    experiment = load_experiment(None, ["runtime.mode=realtime", "runtime.emulate=epuck_ros2"])
    options = RuntimeOptions(**experiment.config.runtime.model_dump())
    assert options.bridges
    params = yaml.safe_load(write_params_file(_spec(), tmp_path, options).read_text())
    assert params["/world"]["ros__parameters"]["emulate"] == "epuck_ros2"
    bridge = params["/**/epuck_bridge"]["ros__parameters"]
    assert bridge["useful_range_m"] == WorldParams().proximity.range_m
    assert bridge["robot"]["max_wheel_speed_radps"] == WorldParams().robot.max_wheel_speed_radps
    assert params["/recorder"]["ros__parameters"]["use_sim_time"] is True


def test_no_world_means_no_sim_time_for_the_recorder(tmp_path: Path) -> None:
    options = RuntimeOptions(mode="realtime", world="none")
    assert options.bridges
    params = yaml.safe_load(write_params_file(_spec(), tmp_path, options).read_text())
    assert params["/recorder"]["ros__parameters"]["use_sim_time"] is False
    assert not RuntimeOptions().bridges


def test_network_profile_is_fast_dds_xml_with_udp_only_and_the_peers(tmp_path: Path) -> None:
    path = write_network_profile(tmp_path / "p.xml", ["10.231.0.1", "10.231.0.2"])
    ns = {"f": "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"}
    root = ET.parse(path).getroot()
    rtps = root.find("f:profiles/f:participant/f:rtps", ns)
    assert rtps.find("f:useBuiltinTransports", ns).text == "false"
    peers = [a.text for a in rtps.iterfind(".//f:initialPeersList//f:address", ns)]
    assert peers == ["10.231.0.1", "10.231.0.2"]
    assert root.find(".//f:transport_descriptor/f:type", ns).text == "UDPv4"
    no_peers = write_network_profile(tmp_path / "q.xml")
    assert ET.parse(no_peers).getroot().find(".//f:initialPeersList", ns) is None
    env = isolated_ros_env(7, base={"ROS_STATIC_PEERS": "x"}, network_profile=path)
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SUBNET"
    assert env["FASTRTPS_DEFAULT_PROFILES_FILE"] == str(path)
    assert "ROS_STATIC_PEERS" not in env
    assert isolated_ros_env(7, base={})["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"


def test_a_fixed_ros_domain_id_is_that_one_or_refused(tmp_path: Path, monkeypatch) -> None:
    from swarm_nav.experiment.domains import NoFreeDomain, acquire_domain

    monkeypatch.setenv("SWARM_NAV_LOCK_DIR", str(tmp_path))
    with acquire_domain(exact=42) as lease:
        assert lease.domain_id == 42
        with pytest.raises(NoFreeDomain, match="42"):
            acquire_domain(exact=42)
        assert acquire_domain().domain_id != 42
    assert load_experiment(None, ["runtime.ros_domain_id=42"]).config.runtime.ros_domain_id == 42
    with pytest.raises(ConfigError, match=r"runtime\.ros_domain_id"):
        load_experiment(None, ["runtime.ros_domain_id=300"])
