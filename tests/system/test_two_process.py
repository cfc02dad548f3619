"""Two real processes exchange NavMessage over DDS on an isolated domain."""

from __future__ import annotations

import signal
import subprocess
import sys
from pathlib import Path

import pytest
import waits

PEER = Path(__file__).with_name("ros_peer.py")


def test_nav_message_crosses_processes(ros_env: dict[str, str]) -> None:
    assert ros_env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    listener = subprocess.Popen(
        [sys.executable, str(PEER), "listen", "42"], env=ros_env,
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    talker = subprocess.Popen(
        [sys.executable, str(PEER), "talk", "42"], env=ros_env,
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    try:
        [(listened, out, err)] = waits.stop_output(listener, None, 60)  # ends on its first
    finally:
        [(talked, _, talker_err)] = waits.stop_output(talker, signal.SIGINT, 10)
    assert listened == 0 or (listened == waits.TEARDOWN_HUNG and "STOPPING" in err), err
    assert "RECEIVED sender=42" in out
    # A peer stops on SIGINT (0); its middleware teardown may then hang and be ended by its
    # deadline (TEARDOWN_HUNG), after it said STOPPING. Anything else is a failure.
    assert talked == 0 or (talked == waits.TEARDOWN_HUNG and "STOPPING" in talker_err), \
        (talked, talker_err)


def test_other_domain_hears_nothing(ros_env: dict[str, str]) -> None:
    # The isolation the experiments rely on: a listener on another domain gets nothing.
    from swarm_nav.experiment.domains import acquire_domain, isolated_ros_env

    with acquire_domain() as other:
        assert other.domain_id != int(ros_env["ROS_DOMAIN_ID"])
        listener = subprocess.Popen(
            [sys.executable, str(PEER), "listen", "42"],
            env=isolated_ros_env(other.domain_id),
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        )
        talker = subprocess.Popen(
            [sys.executable, str(PEER), "talk", "42"], env=ros_env,
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        )
        try:
            with pytest.raises(subprocess.TimeoutExpired):
                listener.communicate(timeout=6)
        finally:
            waits.stop_output([talker, listener], signal.SIGINT, 20)
