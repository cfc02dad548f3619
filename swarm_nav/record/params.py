"""Defaults of the recorder (one frozen dataclass, one ROS parameter per field) and their checks.

Pure (no rclpy): the node declares one parameter per field and validate() checks them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from .writer import COMPRESSION_TYPES


@dataclass(frozen=True, slots=True)
class RecorderParams:
    # Bag directory to create (must not hold a bag yet); "" = rosbag2_<date>-<time> in the cwd.
    output_dir: str = ""
    discovery_period_s: float = 0.5  # how often the graph is polled for new topics/publishers
    flush_period_s: float = 1.0  # a SIGKILLed recorder loses at most about this much
    drain_period_s: float = 0.05  # how often every subscription is emptied (batch size / latency)
    qos_depth: int = 1000  # keep_last depth of each subscription: the burst it can absorb
    # fnmatch patterns of topic names not to record (exact names work too); empty = all.
    topics_exclude: tuple[str, ...] = ()
    compression: str = "zstd"  # MCAP chunk compression: zstd, lz4 or none


DESCRIPTIONS = {
    "output_dir": "bag directory to create; empty: rosbag2_<date>-<time> in the working dir",
    "discovery_period_s": "period (wall s) of polling the graph for new topics and publishers",
    "flush_period_s": "period (wall s) of flushing the bag: at most this is lost on SIGKILL",
    "drain_period_s": "period (wall s) of emptying every subscription into the bag",
    "qos_depth": "keep_last depth of each recording subscription (burst absorbed per topic)",
    "topics_exclude": "fnmatch patterns of topic names not to record; empty: record all",
    "compression": "MCAP chunk compression: zstd, lz4 or none",
}


class RecorderParamError(ValueError):
    """One bad parameter: the message names the key and what is allowed."""


def validate(params: RecorderParams) -> RecorderParams:
    for name in ("discovery_period_s", "flush_period_s", "drain_period_s"):
        value = getattr(params, name)
        if not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
            raise RecorderParamError(f"{name}: must be a number > 0 (seconds), got {value!r}")
    if not isinstance(params.qos_depth, int) or params.qos_depth < 1:
        raise RecorderParamError(f"qos_depth: must be an integer >= 1, got {params.qos_depth!r}")
    allowed = sorted(c for c in COMPRESSION_TYPES if c)
    if params.compression not in allowed:
        raise RecorderParamError(
            f"compression: must be one of {', '.join(allowed)}, got {params.compression!r}")
    if not all(isinstance(p, str) and p for p in params.topics_exclude):
        raise RecorderParamError(
            f"topics_exclude: must be non-empty strings, got {list(params.topics_exclude)!r}")
    return params


FIELD_NAMES = tuple(f.name for f in fields(RecorderParams))
