"""/map's CDR (record/mapgrid.py) against rclpy's own serialisation of nav_msgs/OccupancyGrid."""

from __future__ import annotations

import nav_msgs.msg as nav_msgs
import numpy as np
import pytest
from rclpy import serialization

from swarm_nav.core.rosmap import OccupancyMap, load_map
from swarm_nav.record.mapgrid import encode_occupancy_grid
from swarm_nav.resources import config_file


@pytest.mark.parametrize("occupancy", [
    load_map(config_file("maps/two_rooms.yaml")),
    OccupancyMap(np.array([[0, 100, -1], [100, 0, 0]], dtype=np.int8), 0.05, -0.3, 0.25),
])
@pytest.mark.parametrize("stamp_ns", [0, 12_300_000_001])
def test_the_bytes_are_rclpys(occupancy, stamp_ns):
    msg = nav_msgs.OccupancyGrid()
    msg.header.frame_id = "arena"
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
    msg.info.map_load_time = msg.header.stamp
    msg.info.resolution = occupancy.resolution_m
    msg.info.width, msg.info.height = occupancy.cols, occupancy.rows
    msg.info.origin.position.x = occupancy.origin_x_m
    msg.info.origin.position.y = occupancy.origin_y_m
    msg.info.origin.orientation.w = 1.0
    msg.data = occupancy.cells.reshape(-1).tolist()
    ours = encode_occupancy_grid(occupancy, stamp_ns)
    theirs = serialization.serialize_message(msg)
    # The same layout and the same bytes, except in CDR's alignment padding,
    # which rclpy's serializer leaves uninitialised (seen to hold garbage).
    assert len(ours) == len(theirs)
    back = serialization.deserialize_message(ours, nav_msgs.OccupancyGrid)
    assert (back.info.width, back.info.height) == (occupancy.cols, occupancy.rows)
    padding = {22, 23}  # after the header's frame_id "arena\0" (16..21), to 4-byte alignment
    assert bytes(b for k, b in enumerate(ours) if k not in padding) == bytes(
        b for k, b in enumerate(theirs) if k not in padding)
    # Row 0 of the message is the map's bottom row (the lowest y).
    assert list(back.data[:occupancy.cols]) == occupancy.cells[0].tolist()


def test_the_in_process_bag_has_the_map_once_transient_local(tmp_path):
    from swarm_nav.core.types import Pose2D, RobotSpec, Role
    from swarm_nav.experiment.simbag import SimBag
    from swarm_nav.record.metrics import iter_decoded
    from swarm_nav.record.reader import open_bag

    path = str(config_file("maps/cluttered.yaml"))
    roster = [RobotSpec(0, Role.T, Pose2D(0.85, 0.85, 0.0)),
              RobotSpec(1, Role.D, Pose2D(-0.85, -0.85, 0.0))]
    for name, map_path in (("plain", ""), ("map", path)):
        bag = SimBag(tmp_path / name, roster, 0.1, map_path)
        bag.close()
    with open_bag(tmp_path / "plain") as reader:
        assert "/map" not in reader.topics
    with open_bag(tmp_path / "map") as reader:
        info = reader.topics["/map"]
        assert info.type == "nav_msgs/msg/OccupancyGrid"
        assert "transient_local" in info.offered_qos_profiles
    messages = list(iter_decoded(tmp_path / "map", ["/map"]))
    assert len(messages) == 1
    grid = messages[0][1]
    occupancy = load_map(path)
    assert (grid.info.width, grid.info.height) == (occupancy.cols, occupancy.rows)
    assert list(grid.data) == occupancy.cells.reshape(-1).tolist()
