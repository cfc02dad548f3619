"""/map: an arena's map (core/rosmap.py) as nav_msgs/OccupancyGrid in CDR, without rclpy.

Published once by the world node with transient-local durability (MAP_QOS_SPEC: what RViz's and
Foxglove's map displays ask for, so a viewer that joins later still gets it) and written at
tick 0 into the in-process bag, the same bytes. The grid is in the `arena` frame, stamped at
sim time 0; data row-major from the map's origin (the lower-left cell), 0 free, 100 occupied,
-1 unknown, as map_server publishes it.
"""

from __future__ import annotations

import struct

from swarm_nav.core.rosmap import OccupancyMap
from swarm_nav.record.cdr import ARENA_FRAME, ENCAPSULATION

MAP_TOPIC = "/map"
MAP_TYPE = "nav_msgs/msg/OccupancyGrid"
MAP_QOS_SPEC = {"history": "keep_last", "depth": 1, "reliability": "reliable",
                "durability": "transient_local"}


def _pad(buf: bytearray, align: int) -> None:
    # CDR aligns each primitive to its size, counted from the end of the encapsulation header.
    buf.extend(b"\x00" * (-(len(buf) - 4) % align))


def encode_occupancy_grid(occupancy: OccupancyMap, stamp_ns: int = 0) -> bytes:
    """CDR of the nav_msgs/OccupancyGrid of a map."""
    buf = bytearray(ENCAPSULATION)
    sec, nsec = divmod(int(stamp_ns), 1_000_000_000)
    frame = ARENA_FRAME.encode() + b"\x00"
    buf += struct.pack("<iII", sec, nsec, len(frame)) + frame  # header
    _pad(buf, 4)
    buf += struct.pack("<iIfII", sec, nsec, occupancy.resolution_m, occupancy.cols,
                       occupancy.rows)  # info: map_load_time, resolution, width, height
    _pad(buf, 8)
    buf += struct.pack("<7d", occupancy.origin_x_m, occupancy.origin_y_m, 0.0,
                       0.0, 0.0, 0.0, 1.0)  # info.origin: position, orientation (yaw 0)
    data = occupancy.cells.astype("<i1").tobytes()
    buf += struct.pack("<I", len(data)) + data
    return bytes(buf)
