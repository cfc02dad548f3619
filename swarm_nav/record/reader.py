"""Reading, summarising and recovering the bags that writer.BagWriter makes.

BagReader is the one way a bag is read, as rosbag2_py's SequentialReader: opened once (a bag
directory, its files in metadata.yaml's order, or one .mcap file; each file's summary parsed
once), it answers the bag's metadata (`info`: topics, types, counts, time span, completeness),
the schema record of each type (`schemas`), the rosbag2 custom data, and reads filtered by
topic (`messages`). `read_bag` and `bag_info` are its one-call forms. `recover` repairs the bag of a
recorder that was killed (SIGKILL, power cut): its MCAP file has no summary and no footer and
there is no metadata.yaml. The file is streamed record by record; everything up to the last
complete chunk (or un-chunked record) is kept, the torn tail is dropped, and a valid file with
summary, footer and `rosbag2` metadata record is written under a temporary name and renamed
over the old one; then metadata.yaml is written. No rclpy needed.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

import yaml
from mcap.reader import make_reader
from mcap.records import Channel, Footer, Header, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap.summary import Summary

from .writer import (
    METADATA_FILE,
    BagStats,
    BagWriter,
    TopicRecord,
    build_metadata,
    write_metadata_file,
)


class BagMessage(NamedTuple):
    topic: str
    type: str
    log_time_ns: int
    data: bytes


class BagIncompleteError(RuntimeError):
    """The MCAP file has no footer/summary: its writer did not finish (see recover())."""


@dataclass
class TopicInfo:
    type: str
    message_count: int
    offered_qos_profiles: str = ""
    type_description_hash: str = ""
    definition: str = ""  # the ros2msg schema text the bag carries for the type ("" if none)


@dataclass
class BagInfo:
    path: Path
    files: list[Path]
    topics: dict[str, TopicInfo]
    message_count: int
    start_ns: int | None
    end_ns: int | None
    complete: bool  # every file has its footer and summary
    has_metadata_yaml: bool

    @property
    def duration_ns(self) -> int:
        if self.start_ns is None or self.end_ns is None:
            return 0
        return self.end_ns - self.start_ns

    @property
    def types(self) -> dict[str, str]:
        return {name: t.type for name, t in self.topics.items()}

    @property
    def counts(self) -> dict[str, int]:
        return {name: t.message_count for name, t in self.topics.items()}


@dataclass
class RecoveryReport:
    path: Path
    file: Path | None
    was_complete: bool  # the file already had its footer: nothing was rewritten
    rewritten: bool  # a new file replaced the torn one
    metadata_written: bool
    messages_per_topic: dict[str, int] = field(default_factory=dict)
    start_ns: int | None = None
    end_ns: int | None = None
    bytes_before: int = 0  # the file's size before recovery
    bytes_dropped: int = 0  # torn tail: the partial chunk (or record) after the last whole one
    stop_reason: str = ""

    @property
    def message_count(self) -> int:
        return sum(self.messages_per_topic.values())

    def __str__(self) -> str:
        if self.file is None:
            return f"{self.path}: no .mcap file found, nothing recovered"
        what = ("already complete" if self.was_complete
                else f"recovered {self.message_count} messages")
        topics = ", ".join(f"{t}: {n}" for t, n in sorted(self.messages_per_topic.items()))
        span = ((self.end_ns - self.start_ns) / 1e9
                if self.start_ns is not None and self.end_ns is not None else 0.0)
        tail = f", dropped a torn tail of {self.bytes_dropped} bytes" if self.bytes_dropped else ""
        meta = ", wrote metadata.yaml" if self.metadata_written else ""
        return f"{self.file}: {what} over {span:.3f} s ({topics}){tail}{meta}"


# -- locating files -------------------------------------------------------------------------------

def _bag_files(path: Path) -> tuple[Path, list[Path]]:
    """(bag directory, its .mcap files in order) for a directory or a file path."""
    path = Path(path)
    if path.is_file():
        return path.parent, [path]
    if not path.is_dir():
        raise FileNotFoundError(f"no bag at {path}")
    meta = path / METADATA_FILE
    if meta.is_file():
        info = yaml.safe_load(meta.read_text(encoding="utf-8"))["rosbag2_bagfile_information"]
        files = [path / Path(p).name for p in info.get("relative_file_paths", [])]
        if files and all(f.is_file() for f in files):
            return path, files
    return path, sorted(path.glob("*.mcap"))


def _summary(f: Any) -> tuple[Any, Summary | None]:
    """A reader of the open file and its summary, None for a file without one. The reader
    keeps the summary: what reads the file next through it does not parse it again."""
    try:
        reader = make_reader(f)
        return reader, reader.get_summary()
    except Exception:  # a torn file fails in many ways (bad magic, struct.error, McapError)
        return None, None


@dataclass
class _File:
    """One open file of a bag: its reader and summary (None: torn), and for a torn file what
    one tolerant pass over it found."""

    path: Path
    handle: Any
    reader: Any
    summary: Summary | None
    streamed: _Tolerant | None = None
    counts: dict[str, int] = field(default_factory=dict)  # torn: messages per topic
    span: tuple[int, int] | None = None  # torn: first and last log time

    def stream(self) -> _Tolerant:
        """The tolerant pass over a torn file (made once): its channels, schemas and counts."""
        if self.streamed is None:
            self.streamed = _Tolerant(self.path)
            for rec in self.streamed:
                if rec.kind == "message":
                    self.counts[rec.topic] = self.counts.get(rec.topic, 0) + 1
                    t = rec.message.log_time
                    self.span = (t, t) if self.span is None else (
                        min(self.span[0], t), max(self.span[1], t))
        return self.streamed


class BagReader:
    """A bag opened once: metadata, topics, schemas and filtered reads (module docstring).

    Use it as a context manager (or call close()); what it answers is computed once.
    """

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = Path(path)
        self.bag_dir, paths = _bag_files(self.path)
        self._files: list[_File] = []
        try:
            for file in paths:
                handle = open(file, "rb")  # noqa: SIM115 (closed by close())
                self._files.append(_File(file, handle, *_summary(handle)))
        except BaseException:
            self.close()
            raise
        self._info: BagInfo | None = None

    def __enter__(self) -> BagReader:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        for f in self._files:
            f.handle.close()

    @property
    def files(self) -> list[Path]:
        return [f.path for f in self._files]

    @property
    def complete(self) -> bool:
        """Every file has its summary and footer (and there is a file)."""
        return bool(self._files) and all(f.summary is not None for f in self._files)

    @property
    def info(self) -> BagInfo:
        """Topics, types, message counts and time span, from the summaries (or by streaming)."""
        if self._info is None:
            self._info = self._make_info()
        return self._info

    def _make_info(self) -> BagInfo:
        topics: dict[str, TopicInfo] = {}
        start: int | None = None
        end: int | None = None
        complete = bool(self._files)
        for f in self._files:
            summary = f.summary
            if summary is not None and summary.statistics is not None:
                stats = summary.statistics
                for cid, channel in summary.channels.items():
                    schema = summary.schemas.get(channel.schema_id)
                    info = topics.setdefault(channel.topic, _topic_info(channel, schema))
                    info.message_count += stats.channel_message_counts.get(cid, 0)
                if stats.message_count:
                    start = stats.message_start_time if start is None else min(
                        start, stats.message_start_time)
                    end = stats.message_end_time if end is None else max(
                        end, stats.message_end_time)
                continue
            complete = False
            stream = f.stream()
            for channel in stream.channels.values():
                topics.setdefault(channel.topic, _topic_info(
                    channel, stream.schemas.get(channel.schema_id)))
            for topic, count in f.counts.items():
                topics[topic].message_count += count
            if f.span is not None:
                start = f.span[0] if start is None else min(start, f.span[0])
                end = f.span[1] if end is None else max(end, f.span[1])
        return BagInfo(
            path=self.bag_dir if self.path.is_dir() else self.path, files=self.files,
            topics=topics, message_count=sum(t.message_count for t in topics.values()),
            start_ns=start, end_ns=end, complete=complete,
            has_metadata_yaml=(self.bag_dir / METADATA_FILE).is_file(),
        )

    @property
    def topics(self) -> dict[str, TopicInfo]:
        return self.info.topics

    def schemas(self) -> dict[str, Schema]:
        """The schema record of every type in the bag (type name -> the first one found, in
        file order); a torn file's are those before its first unreadable record."""
        schemas: dict[str, Schema] = {}
        for f in self._files:
            found = f.summary.schemas.values() if f.summary is not None else (
                f.stream().schemas.values())
            for schema in found:
                schemas.setdefault(schema.name, schema)
        return schemas

    def custom_data(self) -> dict[str, str]:
        """The rosbag2 metadata record's custom_data of the first file that has one."""
        for f in self._files:
            if f.summary is not None:
                records = (m for m in f.reader.iter_metadata())
            else:
                records = (rec.record for rec in _Tolerant(f.path) if rec.kind == "metadata")
            for record in records:
                if record.name == "rosbag2":
                    return _custom_from_record(record)
        return {}

    def messages(self, topics: set[str] | None = None, *,
                 allow_incomplete: bool = False) -> Iterator[BagMessage]:
        """(topic, type, log_time_ns, data) of every message (of `topics`), in log-time order
        per file.

        A file without footer raises BagIncompleteError unless `allow_incomplete`, which streams
        what is readable instead (file order).
        """
        for f in self._files:
            if f.summary is not None:
                for schema, channel, message in f.reader.iter_messages(
                        topics=sorted(topics) if topics else None, log_time_order=True):
                    yield BagMessage(channel.topic, schema.name if schema else "",
                                     message.log_time, message.data)
            elif allow_incomplete:
                for rec in _Tolerant(f.path):
                    if rec.kind == "message" and (not topics or rec.topic in topics):
                        yield BagMessage(rec.topic, rec.type, rec.message.log_time,
                                         rec.message.data)
            else:
                raise BagIncompleteError(
                    f"{f.path} has no footer (recorder killed?): run recover()")


Bag = str | os.PathLike[str] | BagReader  # what the functions that read a bag take


@contextlib.contextmanager
def open_bag(bag: Bag) -> Iterator[BagReader]:
    """`bag` itself when it is an open BagReader (left open), else the bag at that path opened
    for the block."""
    if isinstance(bag, BagReader):
        yield bag
        return
    with BagReader(bag) as reader:
        yield reader


# -- reading --------------------------------------------------------------------------------------

def read_bag(path: str | os.PathLike[str], *, allow_incomplete: bool = False,
             topics: set[str] | None = None) -> Iterator[BagMessage]:
    """BagReader(path).messages(topics): every message, in log-time order per file."""
    with BagReader(path) as reader:
        yield from reader.messages(topics, allow_incomplete=allow_incomplete)


def bag_info(path: str | os.PathLike[str]) -> BagInfo:
    """BagReader(path).info: topics, types, message counts and time span."""
    with BagReader(path) as reader:
        return reader.info


def _topic_info(channel: Channel, schema: Schema | None) -> TopicInfo:
    return TopicInfo(
        type=schema.name if schema else "", message_count=0,
        offered_qos_profiles=channel.metadata.get("offered_qos_profiles", ""),
        type_description_hash=channel.metadata.get("topic_type_hash", ""),
        definition=(schema.data.decode("utf-8", "replace")
                    if schema is not None and schema.encoding == "ros2msg" else ""),
    )


# -- tolerant streaming ---------------------------------------------------------------------------

@dataclass
class _Record:
    kind: str  # schema, channel, message, metadata, other
    record: Any
    topic: str = ""
    type: str = ""
    channel: Channel | None = None
    schema: Schema | None = None

    @property
    def message(self) -> Message:
        return self.record


class _Tolerant:
    """Streams the records of a possibly torn MCAP file and remembers where it had to stop."""

    def __init__(self, file: Path) -> None:
        self.file = file
        self.stop_reason = ""
        self.good_offset = 0
        self.schemas: dict[int, Schema] = {}
        self.channels: dict[int, Channel] = {}

    def __iter__(self) -> Iterator[_Record]:
        with open(self.file, "rb") as f:
            reader = StreamReader(f, validate_crcs=True)
            records = reader.records
            while True:
                try:
                    rec = next(records)
                except StopIteration:
                    return
                except Exception as exc:
                    # A truncated record (EndOfFile, struct.error), a torn chunk (CRC or zstd
                    # error), an empty file (bad magic): what came before is whole, the rest is
                    # lost. The mcap package raises all of these kinds, hence the broad catch.
                    self.stop_reason = f"{type(exc).__name__}: {exc}".strip()
                    return
                # Records are yielded once they are read whole (chunks with all their content),
                # so the stream position now is the end of good data.
                self.good_offset = f.tell()
                if isinstance(rec, Schema):
                    self.schemas[rec.id] = rec
                    yield _Record("schema", rec)
                elif isinstance(rec, Channel):
                    self.channels[rec.id] = rec
                    schema = self.schemas.get(rec.schema_id)
                    yield _Record("channel", rec, rec.topic, schema.name if schema else "",
                                  rec, schema)
                elif isinstance(rec, Message):
                    channel = self.channels.get(rec.channel_id)
                    if channel is None:
                        continue  # cannot happen with our writer: channels precede messages
                    schema = self.schemas.get(channel.schema_id)
                    yield _Record("message", rec, channel.topic, schema.name if schema else "",
                                  channel, schema)
                elif isinstance(rec, Metadata):
                    yield _Record("metadata", rec)
                elif not isinstance(rec, (Header, Footer)):
                    yield _Record("other", rec)


# -- recovery -------------------------------------------------------------------------------------

def recover(path: str | os.PathLike[str]) -> RecoveryReport:
    """Make the bag at `path` (directory or .mcap) readable again; report what it holds.

    A complete file only gets a missing metadata.yaml; a torn one is rewritten from its whole
    records. The metadata.yaml goes into the file's directory.
    """
    with BagReader(path) as bag:
        bag_dir, files = bag.bag_dir, bag.files
        if not files:
            return RecoveryReport(Path(path), None, False, False, False,
                                  stop_reason="no .mcap file")
        if len(files) > 1:
            raise ValueError(f"{bag_dir}: recover() handles one-file bags, found {len(files)}")
        file = files[0]
        size = file.stat().st_size
        if bag.complete:
            return _complete(bag, size)

    tmp_name = file.name + ".recovering"
    (bag_dir / tmp_name).unlink(missing_ok=True)
    stream = _Tolerant(file)
    writer = BagWriter(bag_dir, file_name=tmp_name, listed_name=file.name,
                       write_metadata_yaml=False)
    try:
        for rec in stream:
            if rec.kind == "channel":
                _add_channel(writer, rec)
            elif rec.kind == "message":
                if not writer.has_topic(rec.topic):
                    _add_channel(writer, rec)
                m = rec.message
                writer.write(rec.topic, m.data, m.log_time, m.publish_time)
            elif rec.kind == "metadata" and rec.record.name == "rosbag2":
                writer.custom_data = _custom_from_record(rec.record) or writer.custom_data
        metadata = writer.close()
    except BaseException:
        writer.close()
        (bag_dir / tmp_name).unlink(missing_ok=True)
        raise
    with open(bag_dir / tmp_name, "rb") as f:
        os.fsync(f.fileno())
    os.replace(bag_dir / tmp_name, file)
    write_metadata_file(bag_dir, metadata or writer.metadata())
    stats = writer.stats()
    return RecoveryReport(
        bag_dir, file, False, True, True, writer.message_counts(), stats.start_ns, stats.end_ns,
        size, max(0, size - stream.good_offset), stream.stop_reason or "end of stream",
    )


def _complete(bag: BagReader, size: int) -> RecoveryReport:
    """recover() of a bag whose file is complete: only a missing metadata.yaml is written."""
    info, file = bag.info, bag.files[0]
    report = RecoveryReport(bag.bag_dir, file, True, False, False,
                            {t: i.message_count for t, i in info.topics.items()},
                            info.start_ns, info.end_ns, size, 0, "file is complete")
    if not (bag.bag_dir / METADATA_FILE).is_file():
        stats = BagStats(
            [TopicRecord(name, i.type, i.offered_qos_profiles or "[]",
                         i.type_description_hash, i.message_count)
             for name, i in info.topics.items()], info.start_ns, info.end_ns)
        write_metadata_file(bag.bag_dir, build_metadata(stats, file.name, bag.custom_data()))
        report.metadata_written = True
    return report


def _add_channel(writer: BagWriter, rec: _Record) -> None:
    channel, schema = rec.channel, rec.schema
    if channel is None or writer.has_topic(channel.topic):
        return
    definition = schema.data.decode("utf-8") if schema is not None else ""
    writer.add_topic(
        channel.topic, schema.name if schema else "",
        channel.metadata.get("offered_qos_profiles", "[]"),
        channel.metadata.get("topic_type_hash", ""), definition=definition,
    )


def _custom_from_record(record: Metadata) -> dict[str, str]:
    try:
        data = yaml.safe_load(record.metadata.get("serialized_metadata", "")) or {}
        return {str(k): str(v) for k, v in (data.get("custom_data") or {}).items()}
    except (yaml.YAMLError, AttributeError):
        return {}
