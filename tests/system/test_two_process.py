"""Two real processes exchange NavMessage over DDS on an isolated domain."""

from __future__ import annotations

import signal
import subprocess
import sys
from pathlib import Path

import pytest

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
        out, err = listener.communicate(timeout=60)
    finally:
        talker.send_signal(signal.SIGINT)
        try:
            talker.wait(timeout=10)
        except subprocess.TimeoutExpired:
            talker.kill()
        listener.kill()
    assert listener.returncode == 0, err
    assert "RECEIVED sender=42" in out
    assert talker.returncode in (0, -signal.SIGINT), talker.stderr.read()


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
            for proc in (talker, listener):
                proc.send_signal(signal.SIGINT)
            for proc in (talker, listener):
                try:
                    proc.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    proc.kill()
                    proc.wait()
