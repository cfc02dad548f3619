"""`swarm-nav bag info` and `bag recover`, and what `bag replay` needs that is not ROS: the
recovered copy of a torn bag and the QoS to offer per topic. No rclpy here.

info prints what `ros2 bag info` prints (rosbag2_py's format_bag_metadata: 19-column labels,
one `Topic: ... | Type: ... | Count: ... | Serialization Format: cdr` line per topic), plus the
recorded sim-time span and trial events when the bag has them, and a Status line for a bag
whose recorder did not finish.

A torn bag (recorder SIGKILLed: no summary, no footer, no metadata.yaml) is never repaired in
place by replay or info: replay recovers a copy in a temporary directory with the reader's
`recover()` and plays that; `bag recover` writes a repaired copy (or, with --in-place, repairs
the original).
"""

from __future__ import annotations

import contextlib
import os
import shutil
import sys
import tempfile
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import yaml

from swarm_nav.record.reader import BagInfo, BagReader, RecoveryReport, bag_info, recover
from swarm_nav.record.writer import METADATA_FILE
from swarm_nav.tools import PROG
from swarm_nav.tools.ros_env import ToolError

LABEL_WIDTH = 19  # rosbag2: the longest label plus one space
DEFAULT_REPLAY_DEPTH = 100


def _label(name: str) -> str:
    return f"{name + ':':<{LABEL_WIDTH}}"


def format_size(n_bytes: int) -> str:
    size, units, i = float(n_bytes), ("B", "KiB", "MiB", "GiB", "TiB"), 0
    while size >= 1024 and i < 4:
        size /= 1024
        i += 1
    return f"{size:.0f} {units[i]}" if i == 0 else f"{size:.1f} {units[i]}"


def format_duration_ns(ns: int) -> str:
    return f"{ns // 1_000_000_000}.{ns % 1_000_000_000:09d}"


def format_time_point(ns: int) -> str:
    """rosbag2's `Mon dd YYYY HH:MM:SS.nnnnnnnnn (sec.nsec)`, local time."""
    seconds = ns // 1_000_000_000
    local = time.localtime(seconds)
    date = time.strftime("%b %e %Y", local)
    clock = time.strftime("%H:%M:%S", local)
    return f"{date} {clock}.{ns % 1_000_000_000:09d} ({format_duration_ns(ns)})"


def _ros_distro(info: BagInfo) -> str:
    meta = info.path / METADATA_FILE if info.path.is_dir() else info.path.parent / METADATA_FILE
    with contextlib.suppress(OSError, yaml.YAMLError, AttributeError, TypeError):
        data = yaml.safe_load(meta.read_text())["rosbag2_bagfile_information"]
        return str(data.get("ros_distro") or "unknown")
    return "jazzy" if info.files else "unknown"


def _bag_root(info: BagInfo) -> Path:
    return info.path if info.path.is_dir() else info.path.parent


def format_info(info: BagInfo, sim_span_s: tuple[float, float] | None = None,
                events: list | None = None) -> str:
    root = _bag_root(info)
    files = [str(f.relative_to(root)) if f.is_relative_to(root) else str(f) for f in info.files]
    size = sum(f.stat().st_size for f in info.files if f.exists())
    start = info.start_ns or 0
    end = info.end_ns or start
    indent = " " * LABEL_WIDTH
    lines = ["", _label("Files") + (files[0] if files else "")]
    lines += [indent + f for f in files[1:]]
    lines += [
        _label("Bag size") + format_size(size),
        _label("Storage id") + "mcap",
        _label("ROS Distro") + _ros_distro(info),
        _label("Duration") + format_duration_ns(end - start) + "s",
        _label("Start") + format_time_point(start),
        _label("End") + format_time_point(end),
        _label("Messages") + str(info.message_count),
    ]
    topics = sorted(info.topics.items())
    topic_lines = [f"Topic: {name} | Type: {t.type} | Count: {t.message_count} | "
                   f"Serialization Format: cdr" for name, t in topics]
    lines.append(_label("Topic information") + (topic_lines[0] if topic_lines else ""))
    lines += [indent + line for line in topic_lines[1:]]
    lines += [_label("Service") + "0", "Service information: "]
    if sim_span_s is not None:
        first, last = sim_span_s
        lines.append(_label("Sim time") + f"{first:.3f} s .. {last:.3f} s (recorded /clock)")
    if events:
        shown = [f"{e.kind.name} at {e.sim_time_s:.1f} s"
                 + (f" (robot {e.robot_id})" if e.robot_id >= 0 else "") for e in events]
        lines.append(_label("Trial events") + shown[0])
        lines += [indent + s for s in shown[1:]]
    if info.complete:
        status = "complete"
    else:
        status = ("INCOMPLETE: no summary/footer, the recorder did not finish (killed?); the "
                  "figures above are the readable records. `swarm-nav bag recover` repairs a "
                  "copy; `swarm-nav bag replay` recovers one by itself")
    lines.append(_label("Status") + status)
    return "\n".join(lines) + "\n"


def describe(bag: str | os.PathLike[str]) -> str:
    """The whole `bag info` text of a bag (directory or .mcap file)."""
    from swarm_nav.core.types import CLOCK_TOPIC, EVENTS_TOPIC
    from swarm_nav.record.metrics import clock_span_s, load_events

    with BagReader(bag) as reader:
        info = reader.info
        incomplete = not info.complete
        span = events = None
        with contextlib.suppress(Exception):  # extras only: a foreign bag may not decode
            if CLOCK_TOPIC in info.topics:
                span = clock_span_s(reader, allow_incomplete=incomplete)
            if info.topics.get(EVENTS_TOPIC, None) is not None and \
                    info.topics[EVENTS_TOPIC].type == "swarm_nav_msgs/msg/TrialEvent":
                events = load_events(reader, allow_incomplete=incomplete)
    return format_info(info, span, events)


# -- torn bags ----------------------------------------------------------------------------------

def say_if_torn(bag: str | os.PathLike[str]) -> bool:
    """True for a bag whose recorder did not finish, told on stderr (only part of it is
    there): render and metrics then read its readable records."""
    if bag_info(bag).complete:
        return False
    print(f"{PROG}: {bag} was not closed (recorder killed?): using its readable records; "
          f"`{PROG} bag recover` repairs it", file=sys.stderr)
    return True


def _copy_bag(bag: Path, destination: Path) -> Path:
    """Copy the bag's .mcap file(s) (and metadata.yaml) into `destination`; returns it."""
    destination.mkdir(parents=True, exist_ok=True)
    if bag.is_file():
        shutil.copy2(bag, destination / bag.name)
        return destination
    for item in [*sorted(bag.glob("*.mcap")), bag / METADATA_FILE]:
        if item.is_file():
            shutil.copy2(item, destination / item.name)
    return destination


@dataclass
class PlayableBag:
    path: Path  # what to read
    original: Path
    report: RecoveryReport | None  # set when `path` is a recovered copy


@contextlib.contextmanager
def playable(bag: str | os.PathLike[str]) -> Iterator[PlayableBag]:
    """The bag itself when complete, else a recovered temporary copy (removed afterwards)."""
    original = Path(bag)
    info = bag_info(original)
    if not info.files:
        raise ToolError(f"{original}: no .mcap file in this bag")
    if info.complete:
        yield PlayableBag(original, original, None)
        return
    tmp = Path(tempfile.mkdtemp(prefix="swarm_nav-recovered-"))
    try:
        copy = _copy_bag(original, tmp / "bag")
        report = recover(copy)
        yield PlayableBag(copy, original, report)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def recover_bag(bag: str | os.PathLike[str], output: str | os.PathLike[str] | None,
                in_place: bool) -> RecoveryReport:
    source = Path(bag)
    if in_place:
        return recover(source)
    target = Path(output) if output else source.with_name(
        (source.stem if source.is_file() else source.name) + "_recovered")
    if target.exists() and any(target.iterdir()):
        raise ToolError(f"-o {target}: exists and is not empty")
    return recover(_copy_bag(source, target))


# -- QoS of a replayed topic (pure) --------------------------------------------------------------

@dataclass(frozen=True)
class ReplayQos:
    reliable: bool = True
    transient_local: bool = False
    depth: int = DEFAULT_REPLAY_DEPTH


def replay_qos(offered_qos_profiles: str) -> ReplayQos:
    """The QoS to offer when replaying a topic, from its recorded `offered_qos_profiles`.

    Reliable unless every recorded publisher was best effort; transient_local only if every
    one was (a late joiner then still gets the history, as from the original publishers);
    without a readable record: reliable, volatile. Keep-last depth 100 either way.
    """
    try:
        profiles = yaml.safe_load(offered_qos_profiles or "[]") or []
    except yaml.YAMLError:
        profiles = []
    if not isinstance(profiles, list):
        profiles = []
    profiles = [p for p in profiles if isinstance(p, dict)]
    if not profiles:
        return ReplayQos()
    reliability = {str(p.get("reliability", "")).lower() for p in profiles}
    durability = {str(p.get("durability", "")).lower() for p in profiles}
    return ReplayQos(reliable=reliability != {"best_effort"},
                     transient_local=durability == {"transient_local"})
