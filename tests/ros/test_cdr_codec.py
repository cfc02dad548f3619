"""swarm_nav.record.cdr against the reference: convert.* + rclpy serialize/deserialize_message.

Byte equality: Fast DDS leaves CDR padding bytes uninitialized (whatever the buffer held), so
"equal" means the same length, the same bytes wherever the message has data, and zeros in our
padding. Where the padding is comes from an independent generic walker over the rosidl type
description (`padding_mask`), and rclpy must also deserialize our bytes back into the very
message convert built (compared field by field, floats bit for bit), so a wrong mask cannot
hide a wrong byte.
"""

from __future__ import annotations

import ast
import dataclasses
import enum
import itertools
import math
import re
import struct
import time
import tracemalloc
from pathlib import Path

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from geometry_msgs.msg import TwistStamped
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from swarm_nav_msgs.msg import NavMessage, SensorFrame, TrialEvent, WorldState

from swarm_nav.core import types as t
from swarm_nav.core.validation import DropCounter
from swarm_nav.nodes import convert
from swarm_nav.record import cdr
from swarm_nav.record.cdr import CdrError

U32 = 2**32 - 1
# Control periods for which every uint32 tick still has an int32 second.
PERIODS = (1, 1_000, 1_000_000, 50_000_000, 100_000_000, 123_456_789, 400_000_000)
SAMPLES = 250


# --- reference layout and comparisons --------------------------------------------------------

_PRIM = {"boolean": 1, "octet": 1, "uint8": 1, "int8": 1, "char": 1, "int16": 2, "uint16": 2,
         "int32": 4, "uint32": 4, "float": 4, "int64": 8, "uint64": 8, "double": 8}
_ARRAY = re.compile(r"(.+)\[(\d+)\]")


def _walk(typ: str, value, mask: bytearray) -> None:
    """Append to `mask` one byte per CDR byte of `value`: 1 for data, 0 for padding."""
    if typ in _PRIM:
        size = _PRIM[typ]
        mask.extend(bytes(-(len(mask) - 4) % size) + b"\x01" * size)
    elif typ == "string":
        _walk("uint32", 0, mask)
        mask.extend(b"\x01" * (len(value.encode()) + 1))
    elif typ.startswith("sequence<"):
        _walk("uint32", 0, mask)
        for item in value:
            _walk(typ[len("sequence<"):-1], item, mask)
    elif match := _ARRAY.fullmatch(typ):
        assert len(value) == int(match.group(2))
        for item in value:
            _walk(match.group(1), item, mask)
    else:  # a nested message
        for name, sub in type(value).get_fields_and_field_types().items():
            _walk(sub, getattr(value, name), mask)


def padding_mask(msg) -> np.ndarray:
    mask = bytearray(b"\x01" * 4)  # the encapsulation header
    for name, sub in type(msg).get_fields_and_field_types().items():
        _walk(sub, getattr(msg, name), mask)
    return np.frombuffer(bytes(mask), np.uint8).astype(bool)


def canon(value):
    """A comparable form of a message or domain object: types kept, floats as their bits."""
    if hasattr(type(value), "get_fields_and_field_types"):
        return (type(value).__name__, tuple(
            (name, canon(getattr(value, name))) for name in value.get_fields_and_field_types()))
    if dataclasses.is_dataclass(value):
        return (type(value).__name__, tuple(
            canon(getattr(value, f.name)) for f in dataclasses.fields(value)))
    if isinstance(value, tuple) and hasattr(type(value), "_fields"):  # a NamedTuple message
        return (type(value).__name__, tuple(canon(getattr(value, f)) for f in value._fields))
    if isinstance(value, float):
        return ("float", struct.pack("<d", value))
    if isinstance(value, (list, tuple, np.ndarray)) or type(value).__name__ == "array":
        return ("seq", tuple(canon(v) for v in value))
    if isinstance(value, enum.Enum):
        return (type(value).__name__, value.value)
    return (type(value).__name__, value)


def assert_same_cdr(ours: bytes, msg) -> None:
    """`ours` is serialize_message(msg) up to Fast DDS's uninitialized padding."""
    ref = serialize_message(msg)
    mask = padding_mask(msg)
    assert isinstance(ours, bytes)
    assert len(ours) == len(ref) == len(mask)
    a, b = np.frombuffer(ours, np.uint8), np.frombuffer(ref, np.uint8)
    diff = np.flatnonzero(mask & (a != b))
    assert diff.size == 0, f"first data byte differing at {diff[0]}: {ours.hex()} vs {ref.hex()}"
    assert not a[~mask].any(), "padding must be zeros"
    assert canon(deserialize_message(ours, type(msg))) == canon(msg)


def same(a, b) -> bool:
    return canon(a) == canon(b)


# --- random domain objects -------------------------------------------------------------------

def rand_tick(rng: np.random.Generator) -> int:
    return int(rng.choice([0, U32, rng.integers(0, 1000), rng.integers(0, U32, endpoint=True)]))


def rand_id(rng: np.random.Generator) -> int:
    # Ids of 3 to 5 digits make longer frame ids, which shift every later field's alignment.
    return int(rng.integers(0, 12) if rng.random() < 0.7 else rng.integers(0, 65535, endpoint=True))


def rand_float(rng: np.random.Generator, special: bool = True) -> float:
    if special and rng.random() < 0.3:
        return float(rng.choice([0.0, -0.0, math.inf, -math.inf, math.nan, 5e-324, 1.7e308]))
    return float(rng.normal(0.0, 2.0))


def rand_distance(rng: np.random.Generator) -> float:
    """Finite and non-negative (valid everywhere), -0.0 included."""
    return float(rng.choice([0.0, -0.0, abs(rng.normal(0, 1)), 1e300]))


def rand_payload(rng: np.random.Generator, valid: bool = True, sender: int | None = None):
    payload = t.NavPayload(
        sender_id=rand_id(rng) if sender is None else sender,
        role=t.Role(int(rng.integers(0, 3))),
        tick=rand_tick(rng),
        emitting=True,
        cardinality=int(rng.choice([0, 1, rng.integers(0, 1001), 1000, t.CARDINALITY_UNKNOWN])),
        freshness=int(rng.integers(0, U32, endpoint=True)),
        distance_m=rand_distance(rng),
        behaviour=int(rng.integers(0, 5)),
    )
    if valid:
        return payload
    bad = {
        "role": int(rng.choice([3, 200, 255])),
        "emitting": False,
        "cardinality": int(rng.choice([1001, 5000, 65534])),
        "distance_m": float(rng.choice([math.nan, -1.0, math.inf, -math.inf, -5e-324])),
        "behaviour": int(rng.choice([5, 200, 255])),
    }
    field = str(rng.choice(sorted(bad)))
    return payload._replace(**{field: bad[field]})


def rand_reception(rng: np.random.Generator, valid: bool = True, sender: int | None = None):
    payload = rand_payload(rng, valid=valid or rng.random() < 0.5, sender=sender)
    range_m, bearing = rand_distance(rng), rand_float(rng, special=False)
    if not valid and rng.random() < 0.5:  # corrupt the geometry
        if rng.random() < 0.5:
            range_m = float(rng.choice([math.nan, -0.5, math.inf]))
        else:
            bearing = float(rng.choice([math.nan, math.inf, -math.inf]))
    return t.Reception(payload, range_m, bearing)


def rand_frame(rng: np.random.Generator, valid: bool = True, robot_id: int | None = None):
    count = int(rng.choice([0, 0, 1, 3, rng.integers(0, 12)]))
    return t.SensorFrame(
        robot_id=rand_id(rng) if robot_id is None else robot_id,
        tick=rand_tick(rng),
        proximity_m=tuple(rand_float(rng) for _ in range(t.NUM_PROXIMITY_SENSORS)),
        proximity_range_max_m=rand_float(rng),
        receptions=tuple(
            rand_reception(rng, valid=valid or rng.random() < 0.6) for _ in range(count)),
    )


def rand_snapshot(rng: np.random.Generator, period_s: float):
    tick = rand_tick(rng)
    return t.WorldSnapshot(
        tick=tick,
        sim_time_s=tick * period_s,
        robots=tuple(
            t.RobotState(
                robot_id=rand_id(rng),
                role=t.Role(int(rng.integers(0, 3))),
                pose=t.Pose2D(rand_float(rng), rand_float(rng), rand_float(rng)),
                linear_mps=rand_float(rng),
                angular_radps=rand_float(rng),
                responsive=bool(rng.random() < 0.8),
            )
            for _ in range(int(rng.choice([0, 1, 2, 12, rng.integers(0, 20)])))
        ),
        links=tuple(
            t.Link(rand_id(rng), rand_id(rng))
            for _ in range(int(rng.choice([0, 1, 20, rng.integers(0, 40)])))
        ),
    )


def rand_stamp_ns(rng: np.random.Generator) -> int:
    return int(rng.choice([0, rng.integers(0, 10**12), rng.integers(0, 2**31 * 10**9)]))


def rand_text(rng: np.random.Generator) -> str:
    letters = "abcdefghijklmnopqrstuvwxyz_/0123456789"
    return "".join(rng.choice(list(letters), size=int(rng.integers(0, 13))))


def refill_frame_ids(msg, rng: np.random.Generator):
    """The same message with other frame ids: decoders must not assume our own lengths."""
    msg.header.frame_id = rand_text(rng)
    for rec in getattr(msg, "receptions", ()):
        rec.message.header.frame_id = rand_text(rng)
    return msg


def pick_period(rng: np.random.Generator) -> int:
    return int(rng.choice(PERIODS))


# --- sensor frames ---------------------------------------------------------------------------

@pytest.mark.parametrize("seed", range(4))
def test_encode_sensor_frame_matches_rclpy(seed: int) -> None:
    rng = np.random.default_rng(seed)
    for _ in range(SAMPLES):
        frame, period = rand_frame(rng, valid=rng.random() < 0.5), pick_period(rng)
        msg = convert.sensor_frame_to_msg(frame, period)
        assert_same_cdr(cdr.encode_sensor_frame(frame, period), msg)


@pytest.mark.parametrize("seed", range(4))
def test_decode_sensor_frame_restores_the_domain_frame(seed: int) -> None:
    rng = np.random.default_rng(100 + seed)
    for _ in range(SAMPLES):
        frame, period = rand_frame(rng), pick_period(rng)
        senders = {r.payload.sender_id for r in frame.receptions}
        own = next(i for i in itertools.count(frame.robot_id) if i not in senders)
        data = serialize_message(convert.sensor_frame_to_msg(frame, period))
        drops = DropCounter()
        assert same(cdr.decode_sensor_frame(data, own, drops), frame)
        assert drops.total == 0
        sec, nsec = divmod(frame.tick * period, 10**9)
        assert cdr.peek_sensor_frame(data) == (frame.tick, frame.robot_id, frame.tick * period)
        assert deserialize_message(data, SensorFrame).header.stamp == Time(sec=sec, nanosec=nsec)


@pytest.mark.parametrize("seed", range(4))
def test_decode_sensor_frame_validates_and_counts_as_convert(seed: int) -> None:
    rng = np.random.default_rng(200 + seed)
    reasons: set[str] = set()
    for i in range(SAMPLES):
        frame = rand_frame(rng, valid=False)
        senders = [r.payload.sender_id for r in frame.receptions]
        own = int(rng.choice(senders)) if senders and rng.random() < 0.3 else frame.robot_id
        roster = None
        if rng.random() < 0.4:
            roster = {s for s in senders if rng.random() < 0.7} | {own}
        msg = convert.sensor_frame_to_msg(frame, pick_period(rng))
        if i % 2:
            msg = refill_frame_ids(msg, rng)
        data = serialize_message(msg)
        ours, ref = DropCounter(), DropCounter()
        expected = convert.msg_to_sensor_frame(
            deserialize_message(data, SensorFrame), own, ref, roster)
        assert same(cdr.decode_sensor_frame(data, own, ours, roster), expected)
        assert ours.as_dict() == ref.as_dict()
        assert cdr.peek_sensor_frame(data) == (
            msg.tick, msg.robot_id, convert.stamp_ns(msg.header.stamp))
        reasons |= set(ref.as_dict()["by_reason"])
    # The samples must exercise the validation, or the comparison above proves little.
    assert {"own_id", "bad_role", "not_emitting", "bad_cardinality", "bad_distance",
            "bad_range", "bad_bearing"} <= reasons


# --- navigation messages ---------------------------------------------------------------------

@pytest.mark.parametrize("seed", range(3))
def test_nav_matches_convert(seed: int) -> None:
    rng = np.random.default_rng(300 + seed)
    verdicts: set[str] = set()
    for i in range(SAMPLES):
        payload = rand_payload(rng, valid=rng.random() < 0.5)
        if rng.random() < 0.3:  # distances convert lets through (inf) or not (nan, negative)
            payload = payload._replace(distance_m=rand_float(rng))
        stamp = rand_stamp_ns(rng)
        msg = convert.nav_to_msg(payload, Time(sec=stamp // 10**9, nanosec=stamp % 10**9))
        assert_same_cdr(cdr.encode_nav(payload, stamp), msg)
        if i % 2:
            msg.header.frame_id = rand_text(rng)
        data = serialize_message(msg)
        expected = convert.msg_to_nav(deserialize_message(data, NavMessage))
        got = cdr.decode_nav(data)
        assert same(got, expected)
        verdicts.add(got if isinstance(got, str) else "ok")
        if not isinstance(got, str):
            assert same(got, payload)
    assert verdicts == {"ok", "unknown_role", "bad_distance", "bad_cardinality", "bad_behaviour"}


# --- velocity commands -----------------------------------------------------------------------

@pytest.mark.parametrize("seed", range(2))
def test_twist_stamped_matches_convert(seed: int) -> None:
    rng = np.random.default_rng(400 + seed)
    for i in range(SAMPLES):
        command = t.VelocityCommand(rand_float(rng), rand_float(rng))
        robot_id, stamp = rand_id(rng), rand_stamp_ns(rng)
        msg = convert.command_to_msg(
            command, robot_id, Time(sec=stamp // 10**9, nanosec=stamp % 10**9))
        assert_same_cdr(cdr.encode_twist_stamped(command, robot_id, stamp), msg)
        if i % 2:  # fields convert ignores, and another frame id
            msg.header.frame_id = rand_text(rng)
            msg.twist.linear.y, msg.twist.angular.x = rand_float(rng), rand_float(rng)
        data = serialize_message(msg)
        expected = convert.msg_to_command(deserialize_message(data, TwistStamped))
        got = cdr.decode_twist_stamped(data)
        if isinstance(expected, str):
            assert got == expected == "bad_twist"
        else:
            assert got[0] == stamp
            assert same(got[1], expected)
            assert same(got[1], command)


# --- world state, clock, events --------------------------------------------------------------

@pytest.mark.parametrize("seed", range(3))
def test_world_state_matches_convert(seed: int) -> None:
    rng = np.random.default_rng(500 + seed)
    for i in range(SAMPLES // 2):
        period = pick_period(rng)
        snapshot = rand_snapshot(rng, period / 1e9)
        msg = convert.snapshot_to_msg(snapshot, period)
        assert_same_cdr(cdr.encode_world_state(snapshot, period), msg)
        if i % 2:
            msg.header.frame_id = rand_text(rng)
        data = serialize_message(msg)
        decoded = cdr.decode_world_state(data, period / 1e9)
        assert same(decoded, convert.msg_to_snapshot(deserialize_message(data, WorldState),
                                                     period / 1e9))
        assert same(decoded, snapshot)


def test_world_state_with_an_unknown_role_is_rejected_like_convert() -> None:
    snapshot = rand_snapshot(np.random.default_rng(7), 0.1)
    msg = convert.snapshot_to_msg(snapshot, 100_000_000)
    assert msg.robots
    msg.robots[-1].role = 3
    data = serialize_message(msg)
    with pytest.raises(ValueError):
        convert.msg_to_snapshot(deserialize_message(data, WorldState), 0.1)
    with pytest.raises(CdrError, match="role"):
        cdr.decode_world_state(data, 0.1)


def test_clock_matches_rclpy() -> None:
    rng = np.random.default_rng(600)
    for _ in range(SAMPLES):
        stamp = rand_stamp_ns(rng)
        msg = Clock(clock=Time(sec=stamp // 10**9, nanosec=stamp % 10**9))
        assert_same_cdr(cdr.encode_clock(stamp), msg)


def test_trial_event_matches_convert() -> None:
    rng = np.random.default_rng(700)
    for i in range(SAMPLES):
        period = pick_period(rng)
        tick = rand_tick(rng)
        detail = rand_text(rng) + ("" if i % 5 else " é ✓")
        event = t.TrialEvent(t.EventKind(int(rng.integers(0, 6))), tick, tick * (period / 1e9),
                             int(rng.integers(-1, 2**31 - 1)), detail)
        msg = convert.event_to_msg(event, period)
        assert_same_cdr(cdr.encode_trial_event(event, period), msg)
        data = serialize_message(msg)
        decoded = cdr.decode_trial_event(data, period / 1e9)
        assert same(decoded, convert.msg_to_event(deserialize_message(data, TrialEvent),
                                                  period / 1e9))
        assert same(decoded, event)


# --- malformed input -------------------------------------------------------------------------

def _samples() -> dict[str, bytes]:
    rng = np.random.default_rng(800)
    frame = rand_frame(rng, valid=False, robot_id=3)
    while len(frame.receptions) < 3:
        frame = rand_frame(rng, valid=False, robot_id=3)
    snapshot = rand_snapshot(rng, 0.1)
    while not (snapshot.robots and snapshot.links):
        snapshot = rand_snapshot(rng, 0.1)
    return {
        "SensorFrame": cdr.encode_sensor_frame(frame, 100_000_000),
        "NavMessage": cdr.encode_nav(rand_payload(rng), 5 * 10**9),
        "TwistStamped": cdr.encode_twist_stamped(t.VelocityCommand(0.1, 0.2), 3, 10**9),
        "WorldState": cdr.encode_world_state(snapshot, 100_000_000),
        "TrialEvent": cdr.encode_trial_event(
            t.TrialEvent(t.EventKind.TIMEOUT, 9, 0.9, -1, "time is up"), 100_000_000),
    }


SAMPLE_BYTES = _samples()
TYPES = {"SensorFrame": SensorFrame, "NavMessage": NavMessage, "TwistStamped": TwistStamped,
         "WorldState": WorldState, "TrialEvent": TrialEvent}


def decode(name: str, data: bytes, drops: DropCounter | None = None):
    """Run the codec's decoder for `name`; CdrError for a malformed buffer, as a value."""
    try:
        if name == "SensorFrame":
            return cdr.decode_sensor_frame(data, 3, drops if drops is not None else DropCounter())
        if name == "NavMessage":
            result = cdr.decode_nav(data)
        elif name == "TwistStamped":
            result = cdr.decode_twist_stamped(data)
        elif name == "WorldState":
            return cdr.decode_world_state(data, 0.1)
        else:
            return cdr.decode_trial_event(data, 0.1)
    except CdrError as exc:
        return exc
    return CdrError(result) if result == cdr.MALFORMED else result


def rclpy_accepts(name: str, data: bytes) -> bool:
    try:
        deserialize_message(data, TYPES[name])
    except Exception:
        return False
    return True


@pytest.mark.parametrize("name", sorted(SAMPLE_BYTES))
def test_every_truncation_is_malformed(name: str) -> None:
    data = SAMPLE_BYTES[name]
    assert not isinstance(decode(name, data), CdrError)
    drops = DropCounter()
    for size in range(len(data)):
        cut = data[:size]
        assert isinstance(decode(name, cut, drops), CdrError), size
        assert not rclpy_accepts(name, cut), size  # the reference agrees
    assert drops.total == 0, "a dropped frame must not count its receptions"
    if name == "SensorFrame":
        with pytest.raises(CdrError):
            cdr.peek_sensor_frame(data[:25])


@pytest.mark.parametrize("name", sorted(SAMPLE_BYTES))
def test_encapsulation_header(name: str) -> None:
    data = SAMPLE_BYTES[name]
    # Only plain little-endian CDR (00 01) is decoded. Fast DDS also reads PL_CDR_LE (00 03)
    # and the XCDR2 identifiers (00 07, 00 09, 00 0b), whose layout differs; the lockstep
    # publishers never send them, so the codec refuses them rather than misreading them.
    for ident in [*range(256), 0x100, 0x101, 0xFF01]:
        if ident == 1:
            continue
        header = ident.to_bytes(2, "big") + b"\x00\x00"
        assert isinstance(decode(name, header + data[4:]), CdrError), header
    for header in (b"\x00\x00\x00\x00", b"\x01\x01\x00\x00", b"\xff\xff\xff\xff"):
        assert not rclpy_accepts(name, header + data[4:])  # CDR_BE and garbage: as rclpy
    # The two option bytes are ignored, as Fast DDS does.
    for options in (b"\x00\x03", b"\x12\x34"):
        altered = data[:2] + options + data[4:]
        assert rclpy_accepts(name, altered)
        assert same(decode(name, altered), decode(name, data))
    for short in (b"", b"\x00", b"\x00\x01", b"\x00\x01\x00", b"\x00\x01\x00\x00"):
        assert isinstance(decode(name, short), CdrError)


def _absurd(name: str) -> list[bytes]:
    """The sample with a string length or sequence count pushed to 2**32 - 1 (or near)."""
    data = bytearray(SAMPLE_BYTES[name])
    mv = memoryview(data)[4:]
    (n,) = struct.unpack_from("<I", mv, 8)
    spots = [8]  # the header's frame_id length
    off = 12 + n
    off += -off & 3
    if name == "SensorFrame":
        spots.append(off + 4 + 4 + 72)  # reception count
        spots.append(off + 84 + 8)  # first reception's frame_id length
    elif name == "WorldState":
        spots.append(off + 4)  # robot count
    variants = []
    for spot in spots:
        for value in (U32, 2**31, 10**6, 1000):
            changed = bytearray(data)
            struct.pack_into("<I", changed, 4 + spot, value)
            variants.append(bytes(changed))
    if name == "WorldState":  # the link count is the last sequence before the links
        for value in (U32, 10**6):
            changed = bytearray(data)
            links = len(deserialize_message(bytes(data), WorldState).links)
            struct.pack_into("<I", changed, len(changed) - 4 * links - 4, value)
            variants.append(bytes(changed))
    return variants


@pytest.mark.parametrize("name", sorted(SAMPLE_BYTES))
def test_absurd_lengths_fail_fast_without_allocating(name: str) -> None:
    for data in _absurd(name):
        tracemalloc.start()
        # CPU time of this thread, not wall time: a loaded machine may preempt us at any point.
        begin = time.thread_time()
        result = decode(name, data)
        elapsed = time.thread_time() - begin
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        assert isinstance(result, CdrError), data.hex()
        assert not rclpy_accepts(name, data)
        assert elapsed < 0.05 and peak < 100_000, (elapsed, peak)


@pytest.mark.parametrize("name", sorted(SAMPLE_BYTES))
def test_corrupted_bytes_decode_as_the_reference_or_fail_cleanly(name: str) -> None:
    # Random byte changes: only CdrError may escape, and whenever rclpy accepts the bytes the
    # codec's result is what convert makes of rclpy's message.
    rng = np.random.default_rng(900)
    data = SAMPLE_BYTES[name]
    accepted = 0
    for _ in range(400):
        changed = bytearray(data)
        for pos in rng.integers(4, len(data), size=int(rng.integers(1, 4))):
            changed[pos] = int(rng.integers(0, 256))
        changed = bytes(changed)
        drops = DropCounter()
        got = decode(name, changed, drops)
        if not rclpy_accepts(name, changed):
            continue
        msg = deserialize_message(changed, TYPES[name])
        ref_drops = DropCounter()
        try:
            if name == "SensorFrame":
                expected = convert.msg_to_sensor_frame(msg, 3, ref_drops)
            elif name == "NavMessage":
                expected = convert.msg_to_nav(msg)
            elif name == "TwistStamped":
                expected = convert.msg_to_command(msg)
                if not isinstance(expected, str):
                    expected = (convert.stamp_ns(msg.header.stamp), expected)
            elif name == "WorldState":
                expected = convert.msg_to_snapshot(msg, 0.1)
            else:
                expected = convert.msg_to_event(msg, 0.1)
        except ValueError:  # an unknown role or event kind
            assert isinstance(got, CdrError)
            continue
        accepted += 1
        assert same(got, expected), changed.hex()
        assert drops.as_dict() == ref_drops.as_dict()
    assert accepted > 50


def test_encoding_unrepresentable_values_raises_cdr_error() -> None:
    frame = rand_frame(np.random.default_rng(1), robot_id=2)
    with pytest.raises(CdrError):
        cdr.encode_sensor_frame(frame._replace(robot_id=70_000), 100_000_000)
    with pytest.raises(CdrError):
        cdr.encode_sensor_frame(frame._replace(proximity_m=(0.1,) * 7), 100_000_000)
    with pytest.raises(CdrError):
        cdr.encode_sensor_frame(frame._replace(tick=2**32), 100_000_000)
    with pytest.raises(CdrError):
        cdr.encode_clock(2**31 * 10**9)
    with pytest.raises(CdrError):
        cdr.encode_nav(rand_payload(np.random.default_rng(2))._replace(cardinality=-1), 0)


def test_padding_mask_finds_the_padding_fast_dds_leaves() -> None:
    # The mask is what makes the byte comparison honest: check it on a known layout.
    msg = NavMessage(tick=1, sender_id=2, role=1, emitting=True, cardinality=3, freshness=4,
                     distance_m=1.0)
    msg.header.frame_id = "a"  # payload: 8 stamp, 4 length, 'a' NUL, 2 pad, 4 tick, 2 sender,
    mask = padding_mask(msg)  # role, emitting, 2 cardinality, 2 pad, freshness, distance,
    pads = [i - 4 for i in np.flatnonzero(~mask)]  # behaviour (no padding after the end)
    assert pads == [14, 15, 26, 27]
    assert len(mask) == len(serialize_message(msg)) == 4 + 41


def test_codec_imports_no_middleware() -> None:
    # Usable from tools without a ROS environment: pure struct, no rclpy or message package.
    tree = ast.parse(Path(cdr.__file__).read_text())
    roots = {alias.name.split(".")[0] for node in ast.walk(tree) if isinstance(node, ast.Import)
             for alias in node.names}
    roots |= {node.module.split(".")[0] for node in ast.walk(tree)
              if isinstance(node, ast.ImportFrom) and node.module}
    assert not {r for r in roots if r in ("rclpy", "rosidl_runtime_py") or r.endswith(
        ("_msgs", "_interfaces"))}, roots
