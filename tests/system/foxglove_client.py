"""A Foxglove WebSocket client for the system tests: the `websockets` package speaking the
SDK's `foxglove.sdk.v1` subprotocol, as Foxglove does. It reads serverInfo and the advertised
channels, subscribes, and decodes the binary message frames (op 0x01: subscription id u32, log
time u64, payload)."""

from __future__ import annotations

import asyncio
import json
import socket
import struct
import time

import websockets

SUBPROTOCOL = "foxglove.sdk.v1"
MESSAGE_DATA = 0x01
TIME = 0x02


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


async def connect(port: int, timeout_s: float = 30.0):
    """A connection, retried while the server is still starting (refused)."""
    deadline = time.monotonic() + timeout_s
    while True:
        try:
            return await websockets.connect(f"ws://127.0.0.1:{port}",
                                            subprotocols=[SUBPROTOCOL], max_size=None,
                                            open_timeout=10)
        except OSError:
            if time.monotonic() > deadline:
                raise
            await asyncio.sleep(0.1)


async def handshake(ws, wanted: set[str], timeout_s: float = 30.0) -> tuple[dict, dict]:
    """serverInfo, then advertisements until every topic in `wanted` is advertised."""
    info = json.loads(await asyncio.wait_for(ws.recv(), timeout_s))
    channels: dict[str, dict] = {}
    deadline = time.monotonic() + timeout_s
    while not wanted <= channels.keys():
        frame = await asyncio.wait_for(ws.recv(), max(0.1, deadline - time.monotonic()))
        if isinstance(frame, str):
            msg = json.loads(frame)
            if msg.get("op") == "advertise":
                channels.update({c["topic"]: c for c in msg["channels"]})
    return info, channels


async def subscribe(ws, subscriptions: dict[int, int]) -> None:
    await ws.send(json.dumps({"op": "subscribe", "subscriptions": [
        {"id": sub_id, "channelId": channel_id} for sub_id, channel_id in subscriptions.items()]}))


async def messages(ws, sub_id: int, count: int,
                   timeout_s: float = 30.0) -> list[tuple[int, bytes]]:
    """`count` message frames of subscription `sub_id`: (log time, payload)."""
    got = []
    deadline = time.monotonic() + timeout_s
    while len(got) < count:
        frame = await asyncio.wait_for(ws.recv(), max(0.1, deadline - time.monotonic()))
        if isinstance(frame, bytes) and frame[0] == MESSAGE_DATA:
            sid, log_time = struct.unpack_from("<IQ", frame, 1)
            if sid == sub_id:
                got.append((log_time, frame[13:]))
    return got
