"""BagWriter output read back by independent readers (rosbags, mcap_ros2) and by our reader."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
import swarm_nav_msgs.msg as m
import yaml
from builtin_interfaces.msg import Time
from geometry_msgs.msg import TwistStamped
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rclpy.duration import Infinite
from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    LivelinessPolicy,
    QoSProfile,
    ReliabilityPolicy,
)
from rclpy.serialization import serialize_message
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore
from std_msgs.msg import Header

from swarm_nav.record.reader import bag_info, read_bag
from swarm_nav.record.schema import message_definition, type_hash
from swarm_nav.record.writer import (
    STORAGE_FILE,
    BagWriter,
    parse_qos_profiles_yaml,
    qos_profile_dict,
    qos_profiles_yaml,
)

T0 = 1_765_000_000_000_000_000  # ns since the epoch

# What rmw_fastrtps reports for a default reliable publisher (TopicEndpointInfo.qos_profile).
OFFERED = QoSProfile(
    history=HistoryPolicy.UNKNOWN, depth=0, reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE, deadline=Infinite, lifespan=Infinite,
    liveliness=LivelinessPolicy.AUTOMATIC, liveliness_lease_duration=Infinite,
)
OFFERED_YAML = """\
- history: unknown
  depth: 0
  reliability: reliable
  durability: volatile
  deadline:
    sec: 9223372036
    nsec: 854775807
  lifespan:
    sec: 9223372036
    nsec: 854775807
  liveliness: automatic
  liveliness_lease_duration:
    sec: 9223372036
    nsec: 854775807
  avoid_ros_namespace_conventions: false"""


def header(tick: int) -> Header:
    return Header(stamp=Time(sec=tick // 10, nanosec=(tick % 10) * 100_000_000),
                  frame_id="robot_03/base_link")


def nav(tick: int) -> m.NavMessage:
    return m.NavMessage(header=header(tick), tick=tick, sender_id=3, role=m.NavMessage.ROLE_F,
                        emitting=True, cardinality=2, freshness=tick * 7, distance_m=0.1 * tick)


def sensors(tick: int) -> m.SensorFrame:
    return m.SensorFrame(
        header=header(tick), tick=tick, robot_id=3, proximity_range_max_m=0.04,
        proximity_m=[0.04, 0.01 * (tick % 4), 0.04, 0.02, 0.04, 0.04, 0.03, 0.0],
        receptions=[m.IrReception(message=nav(tick), range_m=0.25, bearing_rad=-math.pi / 3)],
    )


TOPICS = {
    "/swarm/tx": ("swarm_nav_msgs/msg/NavMessage", nav),
    "/robot_03/sensors": ("swarm_nav_msgs/msg/SensorFrame", sensors),
    "/robot_03/cmd_vel": ("geometry_msgs/msg/TwistStamped",
                          lambda k: TwistStamped(header=header(k))),
}
N = 40


@pytest.fixture
def bag(tmp_path: Path) -> Path:
    bag_dir = tmp_path / "bag"
    with BagWriter(bag_dir) as writer:
        for name, (type_name, _) in TOPICS.items():
            writer.add_topic(name, type_name, qos_profiles_yaml([OFFERED, OFFERED]),
                             type_hash(type_name))
        writer.add_topic("/never", "std_msgs/msg/String", "[]", "")
        for k in range(N):
            for i, (name, (_, make)) in enumerate(TOPICS.items()):
                writer.write(name, serialize_message(make(k)), T0 + k * 100_000_000 + i,
                             T0 + k * 100_000_000)
            if k == N // 2:
                writer.flush()
    return bag_dir


def test_qos_yaml_is_jazzy_v9_string_form() -> None:
    assert qos_profiles_yaml([OFFERED]) == OFFERED_YAML
    as_dict = {"history": "unknown", "depth": 0, "reliability": 1, "durability": "volatile",
               "deadline": {"sec": 9223372036, "nsec": 854775807}, "lifespan": 2**63 - 1,
               "liveliness": LivelinessPolicy.AUTOMATIC,
               "liveliness_lease_duration": (9223372036, 854775807),
               "avoid_ros_namespace_conventions": False}
    assert qos_profiles_yaml([as_dict]) == OFFERED_YAML
    assert qos_profiles_yaml([]) == "[]"
    assert not OFFERED_YAML.endswith("\n")
    assert parse_qos_profiles_yaml(OFFERED_YAML * 1) == [qos_profile_dict(OFFERED)]
    two = qos_profiles_yaml([OFFERED, QoSProfile(depth=5, durability=1)])
    parsed = parse_qos_profiles_yaml(two)
    assert [p["durability"] for p in parsed] == ["volatile", "transient_local"]
    assert parsed[1]["history"] == "keep_last" and parsed[1]["depth"] == 5
    assert parsed[1]["deadline"] == {"sec": 0, "nsec": 0}  # unspecified stays unspecified
    with pytest.raises(ValueError, match="reliability"):
        qos_profile_dict({"reliability": "sometimes"})


def test_rosbags_reads_the_directory_and_the_file(bag: Path) -> None:
    for path in (bag, bag / STORAGE_FILE):
        with AnyReader([path], default_typestore=get_typestore(Stores.EMPTY)) as reader:
            conns = {c.topic: c for c in reader.connections}
            assert set(conns) == {*TOPICS, "/never"}
            assert {t: c.msgcount for t, c in conns.items()} == {**dict.fromkeys(TOPICS, N),
                                                                  "/never": 0}
            got: dict[str, list] = {t: [] for t in TOPICS}
            for conn, timestamp, raw in reader.messages():
                got[conn.topic].append((timestamp, reader.deserialize(raw, conn.msgtype)))
            qos = conns["/swarm/tx"].ext.offered_qos_profiles
            assert len(qos) == 2 and qos[0].reliability.name == "RELIABLE"
        frames = [msg for _, msg in got["/robot_03/sensors"]]
        assert [f.tick for f in frames] == list(range(N))
        assert frames[5].receptions[0].message.freshness == 35
        assert frames[5].receptions[0].bearing_rad == -math.pi / 3
        assert list(frames[6].proximity_m) == sensors(6).proximity_m.tolist()
        assert [msg.distance_m for _, msg in got["/swarm/tx"]] == [0.1 * k for k in range(N)]
        assert got["/swarm/tx"][3][0] == T0 + 3 * 100_000_000
        assert got["/robot_03/cmd_vel"][7][1].header.stamp.nanosec == 700_000_000


def test_mcap_ros2_decodes_and_file_follows_conventions(bag: Path) -> None:
    with open(bag / STORAGE_FILE, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == "ros2"
        summary = reader.get_summary()
        assert summary.statistics.message_count == 3 * N
        assert summary.statistics.channel_count == 4
        assert summary.chunk_indexes and all(c.compression == "zstd"
                                             for c in summary.chunk_indexes)
        assert all(c.message_index_offsets for c in summary.chunk_indexes)
        for schema in summary.schemas.values():
            assert schema.encoding == "ros2msg"
            assert schema.data.decode() == message_definition(schema.name)
        for channel in summary.channels.values():
            assert channel.message_encoding == "cdr"
            assert set(channel.metadata) == {"offered_qos_profiles", "topic_type_hash"}
        tx = next(c for c in summary.channels.values() if c.topic == "/swarm/tx")
        assert tx.metadata["offered_qos_profiles"] == OFFERED_YAML + "\n" + OFFERED_YAML
        assert tx.metadata["topic_type_hash"] == type_hash("swarm_nav_msgs/msg/NavMessage")
        ticks = [decoded.tick for _, channel, message, decoded
                 in reader.iter_decoded_messages(topics=["/robot_03/sensors"])]
        assert ticks == list(range(N))
        records = list(reader.iter_metadata())
    # The rosbag2 metadata record: written at open and again at close, no wrapper key.
    assert [r.name for r in records] == ["rosbag2", "rosbag2"]
    first, last = (yaml.safe_load(r.metadata["serialized_metadata"]) for r in records)
    assert set(records[1].metadata) == {"serialized_metadata"}
    assert first["message_count"] == 0 and last["message_count"] == 3 * N
    assert last["version"] == 9 and "rosbag2_bagfile_information" not in last


def test_metadata_yaml_has_every_rosbag2_field(bag: Path) -> None:
    info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert set(info) == {
        "version", "storage_identifier", "duration", "starting_time", "message_count",
        "topics_with_message_count", "compression_format", "compression_mode",
        "relative_file_paths", "files", "custom_data", "ros_distro"}
    assert info["version"] == 9 and info["ros_distro"] == "jazzy"
    assert info["storage_identifier"] == "mcap"
    assert info["relative_file_paths"] == [STORAGE_FILE]
    assert info["starting_time"]["nanoseconds_since_epoch"] == T0
    assert info["duration"]["nanoseconds"] == (N - 1) * 100_000_000 + 2
    assert info["message_count"] == 3 * N
    assert info["files"][0]["path"] == STORAGE_FILE and info["files"][0]["message_count"] == 3 * N
    topics = {t["topic_metadata"]["name"]: t for t in info["topics_with_message_count"]}
    meta = topics["/robot_03/sensors"]["topic_metadata"]
    assert meta["type"] == "swarm_nav_msgs/msg/SensorFrame"
    assert meta["serialization_format"] == "cdr"
    assert meta["type_description_hash"].startswith("RIHS01_")
    assert isinstance(meta["offered_qos_profiles"], list)  # a YAML sequence in version 9
    assert meta["offered_qos_profiles"][0]["durability"] == "volatile"
    assert topics["/never"]["message_count"] == 0


def test_our_reader_and_info(bag: Path) -> None:
    messages = list(read_bag(bag))
    assert len(messages) == 3 * N
    assert [msg.log_time_ns for msg in messages] == sorted(msg.log_time_ns for msg in messages)
    topic, type_name, log_time, data = messages[0]
    assert (topic, type_name, log_time) == ("/swarm/tx", "swarm_nav_msgs/msg/NavMessage", T0)
    assert data == serialize_message(nav(0))
    assert len(list(read_bag(bag / STORAGE_FILE, topics={"/swarm/tx"}))) == N
    info = bag_info(bag)
    assert info.complete and info.has_metadata_yaml
    assert info.counts == {**dict.fromkeys(TOPICS, N), "/never": 0}
    assert info.types["/robot_03/cmd_vel"] == "geometry_msgs/msg/TwistStamped"
    assert (info.start_ns, info.duration_ns) == (T0, (N - 1) * 100_000_000 + 2)


def test_close_is_idempotent_and_bags_are_never_overwritten(tmp_path: Path) -> None:
    writer = BagWriter(tmp_path / "b")
    writer.add_topic("/a", "std_msgs/msg/String")
    writer.close()
    assert writer.close() is None
    with pytest.raises(ValueError):
        writer.write("/a", b"\x00\x01\x00\x00\x01\x00\x00\x00\x00", T0)
    with pytest.raises(FileExistsError):
        BagWriter(tmp_path / "b")
    info = bag_info(tmp_path / "b")
    assert info.counts == {"/a": 0} and info.start_ns is None


def test_topic_registration_rules(tmp_path: Path) -> None:
    with BagWriter(tmp_path / "b") as writer:
        first = writer.add_topic("/a", "std_msgs/msg/String", "[]", "INVALID")
        assert writer.add_topic("/a", "std_msgs/msg/String") == first
        with pytest.raises(ValueError, match="std_msgs/msg/String"):
            writer.add_topic("/a", "std_msgs/msg/Header")
        writer.add_topic("/b", "std_msgs/msg/String", "[]", None)  # None: installed hash
        topics = {t.name: t for t in writer.topics}
    assert topics["/a"].type_description_hash == ""  # INVALID is stored as unknown
    assert topics["/b"].type_description_hash == type_hash("std_msgs/msg/String")
    with pytest.raises(ValueError, match="compression"):
        BagWriter(tmp_path / "c", compression="gzip")


def test_file_is_readable_from_the_first_flush(tmp_path: Path) -> None:
    # Header and metadata record are on disk at open: a killed recorder never leaves 0 bytes.
    writer = BagWriter(tmp_path / "b")
    try:
        assert (tmp_path / "b" / STORAGE_FILE).stat().st_size > 0
        assert not (tmp_path / "b" / "metadata.yaml").exists()
    finally:
        writer.close()
