"""ROS domain ids that are unique among everything swarm_nav runs on this machine.

Each trial holds an exclusive advisory lock (flock) on one lock file per domain id for as long
as it runs. flock is released by the kernel when the holder dies, so a crashed orchestrator
never leaks an id, and two orchestrators started at the same moment can never take the same
one. Ids come from 1..100: 0 is everybody's default, and ids above 101 can collide with
ephemeral ports (docs/architecture.md §9).
"""

from __future__ import annotations

import fcntl
import os
import tempfile
from collections.abc import Sequence
from pathlib import Path
from xml.sax.saxutils import escape

from swarm_nav.resources import config_file

DOMAIN_MIN = 1
# In a trial directory, present only while the trial's processes run: where tools (swarm-nav
# topics --trial DIR, tools/ros_env.py) find the trial's ROS domain.
RUNNING_FILE = "running.json"
FASTDDS_PROFILE = config_file("fastdds_localhost.xml")
DOMAIN_MAX = 100


def lock_dir() -> Path:
    base = os.environ.get("SWARM_NAV_LOCK_DIR") or os.path.join(
        tempfile.gettempdir(), f"swarm_nav-domains-{os.getuid()}"
    )
    path = Path(base)
    path.mkdir(mode=0o700, parents=True, exist_ok=True)
    return path


class DomainLease:
    """An exclusively held ROS domain id; release() (or process exit) frees it."""

    def __init__(self, domain_id: int, fd: int) -> None:
        self.domain_id = domain_id
        self._fd: int | None = fd

    def release(self) -> None:
        if self._fd is not None:
            fcntl.flock(self._fd, fcntl.LOCK_UN)
            os.close(self._fd)
            self._fd = None

    def __enter__(self) -> DomainLease:
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()

    def __del__(self) -> None:
        self.release()


class NoFreeDomain(RuntimeError):
    pass


def acquire_domain(start: int | None = None, exact: int | None = None) -> DomainLease:
    """Lock the first free domain id, scanning from `start` (default: spread by pid); with
    `exact`, that id or NoFreeDomain (robots started by hand wait on a known domain)."""
    span = DOMAIN_MAX - DOMAIN_MIN + 1
    first = (os.getpid() if start is None else start - DOMAIN_MIN) % span
    directory = lock_dir()
    candidates = [exact] if exact is not None else [
        DOMAIN_MIN + (first + offset) % span for offset in range(span)]
    for domain_id in candidates:
        fd = os.open(directory / f"{domain_id}.lock", os.O_RDWR | os.O_CREAT, 0o600)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            continue
        return DomainLease(domain_id, fd)
    if exact is not None:
        raise NoFreeDomain(f"ROS domain id {exact} is in use by another swarm_nav trial")
    raise NoFreeDomain(f"all ROS domain ids {DOMAIN_MIN}..{DOMAIN_MAX} are in use by swarm_nav")


def write_network_profile(path: Path, initial_peers: Sequence[str] = ()) -> Path:
    """The Fast DDS profile of a trial whose processes run on several hosts.

    UDPv4 is the only transport, as between hosts (no shared memory, even for two processes
    that happen to share one), and the start-up announcements of config/fastdds_localhost.xml
    are kept. With initial peers (addresses of the trial's hosts) participants announce
    themselves to those by unicast, on the ports of participant ids 0..31 (Fast DDS probes 4
    by default, fewer than the processes of one host); without, by multicast on the subnet.
    """
    peers = "".join(
        f"<locator><udpv4><address>{escape(str(peer))}</address></udpv4></locator>"
        for peer in initial_peers)
    peers_xml = f"\n          <initialPeersList>{peers}</initialPeersList>" if peers else ""
    path.write_text(f"""<?xml version="1.0" encoding="UTF-8" ?>
<!-- Written by swarm_nav (experiment/domains.py) for runtime.discovery: network. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>swarm_nav_udp</transport_id>
        <type>UDPv4</type>
        <maxInitialPeersRange>32</maxInitialPeersRange>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="swarm_nav_network_participant" is_default_profile="true">
      <rtps>
        <userTransports><transport_id>swarm_nav_udp</transport_id></userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <discovery_config>
            <initialAnnouncements>
              <count>40</count>
              <period><nanosec>100000000</nanosec></period>
            </initialAnnouncements>
          </discovery_config>{peers_xml}
        </builtin>
      </rtps>
    </participant>
    <data_writer profile_name="swarm_nav_network_writer" is_default_profile="true">
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod>
      </times>
    </data_writer>
  </profiles>
</dds>
""")
    return path


def isolated_ros_env(domain_id: int, base: dict[str, str] | None = None,
                     network_profile: Path | None = None) -> dict[str, str]:
    """Environment for a child process that only talks to its own trial.

    network_profile (write_network_profile): discovery reaches other hosts (SUBNET range, the
    profile's transport and peers); without it, this host only (LOCALHOST).
    """
    env = dict(os.environ if base is None else base)
    env["ROS_DOMAIN_ID"] = str(domain_id)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "SUBNET" if network_profile else "LOCALHOST"
    env.pop("ROS_STATIC_PEERS", None)
    env.pop("ROS_LOCALHOST_ONLY", None)  # deprecated in Jazzy; conflicts with the range setting
    env.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
    if network_profile is not None:
        env["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(network_profile)
    elif FASTDDS_PROFILE.is_file():
        # Faster start-up discovery (config/fastdds_localhost.xml says why); a user's own
        # profile wins.
        env.setdefault("FASTRTPS_DEFAULT_PROFILES_FILE", str(FASTDDS_PROFILE))
    env["PYTHONUNBUFFERED"] = "1"
    return env
