"""Shared fixtures: an isolated ROS domain per test that needs the middleware."""

from __future__ import annotations

import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from swarm_nav.experiment.domains import DomainLease, acquire_domain, isolated_ros_env

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture
def ros_domain() -> Iterator[DomainLease]:
    """A ROS domain id no other swarm_nav trial or test on this machine is using."""
    lease = acquire_domain()
    try:
        yield lease
    finally:
        lease.release()


@pytest.fixture
def ros_env(ros_domain: DomainLease, tmp_path: Path) -> dict[str, str]:
    """Environment for child processes: the isolated domain with LOCALHOST discovery, and
    ROS logs in the test's own folder rather than ~/.ros."""
    env = isolated_ros_env(ros_domain.domain_id)
    env["ROS_LOG_DIR"] = str(tmp_path / "ros_log")
    return env


@pytest.fixture
def ros_context(ros_domain: DomainLease, ros_env: dict[str, str], monkeypatch):
    """An rclpy context of this test process on the test's domain, with the discovery settings
    its child processes get: the test itself can then talk to them as a world or a robot."""
    import rclpy

    for key in ("ROS_AUTOMATIC_DISCOVERY_RANGE", "FASTRTPS_DEFAULT_PROFILES_FILE"):
        if key in ros_env:
            monkeypatch.setenv(key, ros_env[key])
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=ros_domain.domain_id)
    yield context
    rclpy.try_shutdown(context=context)


@pytest.fixture(scope="session")
def python_exe() -> str:
    return sys.executable


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    # The tier of a test is its folder (docs/architecture.md §10): `pytest -m "not system"`
    # skips the slow one.
    # Tests outside tests/ (the example plugin's, examples/*/tests) are unit tests.
    for item in items:
        path = Path(str(item.fspath))
        if not path.is_relative_to(REPO / "tests"):
            continue
        tier = path.relative_to(REPO / "tests").parts[0]
        if tier in ("ros", "system"):
            item.add_marker(getattr(pytest.mark, tier))
