"""recover(): a bag whose writer died (no footer, no metadata.yaml) becomes a valid bag again."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
import yaml
from rclpy.serialization import serialize_message
from rosbags.highlevel import AnyReader
from std_msgs.msg import String

from swarm_nav.record.reader import BagIncompleteError, bag_info, read_bag, recover
from swarm_nav.record.writer import STORAGE_FILE, BagWriter

T0 = 1_765_000_000_000_000_000


def cdr(text: str) -> bytes:
    return serialize_message(String(data=text))


def killed_bag(tmp_path: Path, extra_tail: bytes | None = None) -> tuple[Path, bytes, int]:
    """A bag as SIGKILL leaves it after 3 flushes: (dir, full file bytes, flushed size).

    Before its copy is taken the writer flushed 25 /a + 10 /b messages; 5 more /a messages are
    only in memory (lost); `extra_tail` bytes stand for a chunk the OS got half of.
    """
    live = BagWriter(tmp_path / "live")
    live.add_topic("/a", "std_msgs/msg/String", "[]", None)
    live.add_topic("/b", "std_msgs/msg/String", "[]", None)
    live.add_topic("/silent", "std_msgs/msg/String", "[]", None)
    t = T0
    for flush in range(3):
        for i in range(5 + 5 * flush):
            t += 1_000_000
            live.write("/a", cdr(f"a{flush}.{i}"), t, t - 10)
        if flush:
            for i in range(5):
                t += 1_000_000
                live.write("/b", cdr(f"b{flush}.{i}"), t, t - 10)
        live.flush()
    flushed = (tmp_path / "live" / STORAGE_FILE).read_bytes()
    for i in range(5):
        live.write("/a", cdr(f"lost{i}"), t + i, t + i)
    live.close()
    full = (tmp_path / "live" / STORAGE_FILE).read_bytes()
    bag = tmp_path / "killed"
    bag.mkdir()
    (bag / STORAGE_FILE).write_bytes(flushed + (extra_tail or b""))
    return bag, full, len(flushed)


def test_recover_keeps_every_flushed_message(tmp_path: Path) -> None:
    bag, full, flushed = killed_bag(tmp_path)
    # The unflushed chunk appears half-written, as the OS may have received part of it.
    (bag / STORAGE_FILE).write_bytes(full[: flushed + (len(full) - flushed) // 3])
    assert not (bag / "metadata.yaml").exists()
    with pytest.raises(BagIncompleteError):
        list(read_bag(bag))
    before = bag_info(bag)
    assert not before.complete and before.counts == {"/a": 30, "/b": 10, "/silent": 0}

    report = recover(bag)
    assert report.rewritten and report.metadata_written and not report.was_complete
    assert report.messages_per_topic == {"/a": 30, "/b": 10, "/silent": 0}
    assert report.bytes_dropped > 0
    assert "recovered 40 messages" in str(report)

    after = bag_info(bag)
    assert after.complete and after.has_metadata_yaml and after.counts == report.messages_per_topic
    assert len([msg.data for msg in read_bag(bag)]) == 40
    with AnyReader([bag]) as reader:
        got = [reader.deserialize(raw, c.msgtype).data for c, _, raw in reader.messages()]
        hashes = {c.topic: c.digest for c in reader.connections}
    assert got[:5] == [f"a0.{i}" for i in range(5)] and "lost0" not in got
    assert all(h.startswith("RIHS01_") for h in hashes.values())  # topic metadata kept
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["message_count"] == 40 and meta["relative_file_paths"] == [STORAGE_FILE]
    assert meta["custom_data"] == {}
    assert sorted(p.name for p in bag.iterdir()) == [STORAGE_FILE, "metadata.yaml"]
    # A second run finds a complete bag and changes nothing.
    again = recover(bag)
    assert again.was_complete and not again.rewritten and not again.metadata_written


@pytest.mark.parametrize("cut", [0, 7, 8, 60, 200, 333, 0.5, 0.75, 0.9, 0.99, -1])
def test_recover_at_any_cut_point(tmp_path: Path, cut: float) -> None:
    bag, full, flushed = killed_bag(tmp_path)
    size = int(flushed * cut) if isinstance(cut, float) else (flushed + cut if cut < 0 else cut)
    (bag / STORAGE_FILE).write_bytes(full[:size])
    report = recover(bag)
    info = bag_info(bag)
    assert info.complete and info.has_metadata_yaml
    assert info.counts.get("/a", 0) == report.messages_per_topic.get("/a", 0)
    assert report.message_count <= 40
    with AnyReader([bag]) as reader:  # always a valid bag, possibly empty
        assert sum(1 for _ in reader.messages()) == report.message_count


def test_recover_after_complete_chunks_is_exact(tmp_path: Path) -> None:
    # Cut exactly at the end of the last flush: nothing is torn, nothing is lost.
    bag, _, _ = killed_bag(tmp_path)
    report = recover(bag)
    assert report.message_count == 40 and report.bytes_dropped == 0


def test_recover_complete_file_without_metadata_yaml(tmp_path: Path) -> None:
    with BagWriter(tmp_path / "b", custom_data={"trial": "7"}) as writer:
        writer.add_topic("/a", "std_msgs/msg/String")
        writer.write("/a", cdr("x"), T0)
    (tmp_path / "b" / "metadata.yaml").unlink()
    report = recover(tmp_path / "b" / STORAGE_FILE)
    assert report.was_complete and report.metadata_written and not report.rewritten
    meta = yaml.safe_load((tmp_path / "b" / "metadata.yaml").read_text())
    assert meta["rosbag2_bagfile_information"]["custom_data"] == {"trial": "7"}
    with AnyReader([tmp_path / "b"]) as reader:
        assert [c.msgcount for c in reader.connections] == [1]


def test_recover_keeps_custom_data_and_handles_empty_dirs(tmp_path: Path) -> None:
    live = BagWriter(tmp_path / "live", custom_data={"trial": "9"})
    live.add_topic("/a", "std_msgs/msg/String")
    live.write("/a", cdr("x"), T0)
    live.flush()
    shutil.copytree(tmp_path / "live", tmp_path / "killed")
    live.close()
    recover(tmp_path / "killed")
    meta = yaml.safe_load((tmp_path / "killed" / "metadata.yaml").read_text())
    assert meta["rosbag2_bagfile_information"]["custom_data"] == {"trial": "9"}
    (tmp_path / "empty").mkdir()
    assert recover(tmp_path / "empty").file is None
