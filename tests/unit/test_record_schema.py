"""rosbag2 message definition texts built from the installed .msg files."""

from __future__ import annotations

from pathlib import Path

import pytest
from mcap_ros2._dynamic import generate_dynamic
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from swarm_nav.record import schema
from swarm_nav.record.schema import (
    SEPARATOR,
    DefinitionNotFoundError,
    field_dependencies,
    find_msg_file,
    message_definition,
    type_hash,
)

SEP = "\n" + "=" * 80 + "\n"


def msg_text(type_name: str) -> str:
    return find_msg_file(type_name).read_text()


def test_separator_is_80_equals() -> None:
    assert SEPARATOR == "=" * 80


def test_sensor_frame_has_each_dependency_once_root_first() -> None:
    text = message_definition("swarm_nav_msgs/msg/SensorFrame")
    assert text.startswith(msg_text("swarm_nav_msgs/msg/SensorFrame"))
    headers = [line for line in text.splitlines() if line.startswith("MSG: ")]
    # Depth first, children sorted, each type once (NavMessage's Header is not repeated).
    assert headers == [
        "MSG: std_msgs/Header",
        "MSG: builtin_interfaces/Time",
        "MSG: swarm_nav_msgs/IrReception",
        "MSG: swarm_nav_msgs/NavMessage",
    ]
    for dep in ("std_msgs/Header", "builtin_interfaces/Time", "swarm_nav_msgs/IrReception"):
        assert text.count(f"{SEP}MSG: {dep}\n") == 1
    assert "/msg/" not in "".join(headers)


def test_exact_text_matches_rosbag2_layout() -> None:
    # rosbag2: root text, then for each dependency "\n" + 80 '=' + "\nMSG: pkg/Type\n" + text.
    def part(t: str) -> str:
        pkg, name = t.split("/")
        return f"{SEP}MSG: {t}\n" + msg_text(f"{pkg}/msg/{name}")

    expected = (msg_text("geometry_msgs/msg/TwistStamped") + part("geometry_msgs/Twist")
                + part("geometry_msgs/Vector3") + part("std_msgs/Header")
                + part("builtin_interfaces/Time"))
    assert message_definition("geometry_msgs/msg/TwistStamped") == expected
    # `pkg/Type` names the same type and hits the same cache entry.
    assert message_definition("geometry_msgs/TwistStamped") is message_definition(
        "geometry_msgs/msg/TwistStamped")


def test_types_without_dependencies_are_their_msg_text() -> None:
    assert message_definition("std_msgs/msg/String") == msg_text("std_msgs/msg/String")
    assert SEPARATOR not in message_definition("swarm_nav_msgs/msg/IrLink")


def test_field_dependencies_parse_every_field_form() -> None:
    text = "\n".join([
        "# comment naming other_pkg/Thing is not a field",
        "uint8 CONST=3  # constants are kept",
        "string<=8 FIXED=\"a # b\"",
        "int32[] unbounded",
        "float64[4] fixed",
        "uint8[<=16] bounded",
        "string<=10 short_name",
        "string<=5[<=3] names",
        "wstring wide",
        "geometry_msgs/Point[] points",
        "geometry_msgs/msg/Pose pose",
        "Local local",
        "Local[<=2] locals",
        "  std_msgs/Header   header   # indented",
    ])
    assert field_dependencies(text, "pkg") == {
        "geometry_msgs/Point", "geometry_msgs/Pose", "pkg/Local", "std_msgs/Header"}


@pytest.fixture
def custom_prefix(tmp_path: Path) -> Path:
    msg = tmp_path / "share" / "demo_msgs" / "msg"
    msg.mkdir(parents=True)
    (msg / "Outer.msg").write_text(
        "# Outer, with every field form\n"
        "uint8 MODE_A=1\n"
        "Inner[] inners          # same-package reference\n"
        "Inner[3] three\n"
        "demo_msgs/Leaf[<=2] leaves\n"
        "string<=12 label\n"
        "int32[<=4] small\n"
    )
    (msg / "Inner.msg").write_text("Leaf leaf\nfloat64 value\n")
    (msg / "Leaf.msg").write_text("bool ok\n")
    schema.clear_cache()
    yield tmp_path
    schema.clear_cache()


def test_custom_package_definition(custom_prefix: Path) -> None:
    text = message_definition("demo_msgs/msg/Outer", prefixes=[custom_prefix])
    outer = (custom_prefix / "share/demo_msgs/msg/Outer.msg").read_text()
    assert text == (outer + f"{SEP}MSG: demo_msgs/Inner\nLeaf leaf\nfloat64 value\n"
                    + f"{SEP}MSG: demo_msgs/Leaf\nbool ok\n")
    # rosbags parses the whole text into types, nested ones included.
    types = get_types_from_msg(text, "demo_msgs/msg/Outer")
    assert set(types) == {"demo_msgs/msg/Outer", "demo_msgs/msg/Inner", "demo_msgs/msg/Leaf"}


def test_missing_type_is_a_clear_error(custom_prefix: Path) -> None:
    with pytest.raises(DefinitionNotFoundError, match="demo_msgs/msg/Nope"):
        message_definition("demo_msgs/msg/Nope", prefixes=[custom_prefix])
    (custom_prefix / "share/demo_msgs/msg/Broken.msg").write_text("Missing dep\n")
    with pytest.raises(DefinitionNotFoundError, match="demo_msgs/msg/Missing"):
        message_definition("demo_msgs/msg/Broken", prefixes=[custom_prefix])
    with pytest.raises(ValueError):
        message_definition("not a type")


def test_search_without_ament_prefix_path(monkeypatch: pytest.MonkeyPatch) -> None:
    # The wheels set no AMENT_PREFIX_PATH: the interpreter prefix must be enough.
    monkeypatch.delenv("AMENT_PREFIX_PATH", raising=False)
    schema.clear_cache()
    assert "MSG: std_msgs/Header" in message_definition("swarm_nav_msgs/msg/NavMessage")


def test_readers_parse_our_definitions() -> None:
    for type_name in ("swarm_nav_msgs/msg/SensorFrame", "swarm_nav_msgs/msg/WorldState",
                      "swarm_nav_msgs/msg/TrialEvent", "geometry_msgs/msg/TwistStamped",
                      "rosgraph_msgs/msg/Clock", "visualization_msgs/msg/MarkerArray"):
        text = message_definition(type_name)
        types = get_types_from_msg(text, type_name)
        assert type_name in types
        store = get_typestore(Stores.EMPTY)
        store.register(types)
        # rosbags computes the same RIHS01 hash as rosidl from our text (no char fields).
        assert store.hash_rihs01(type_name) == type_hash(type_name)
        decoders = generate_dynamic(type_name, text)  # mcap_ros2's parser
        assert type_name in decoders


def test_type_hash_from_installed_description() -> None:
    h = type_hash("swarm_nav_msgs/msg/NavMessage")
    assert h.startswith("RIHS01_") and len(h) == len("RIHS01_") + 64
    assert type_hash("demo_msgs/msg/Absent") == ""
