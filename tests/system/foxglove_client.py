"""A Foxglove WebSocket client for the system tests: the `websockets` package speaking the
SDK's `foxglove.sdk.v1` subprotocol, as Foxglove does. It reads serverInfo and the advertised
channels, subscribes, and decodes the binary message frames (op 0x01: subscription id u32, log
time u64, payload).

A subscription the server refuses as "Unknown channel ID" although it advertised that channel
is sent again. foxglove-sdk 0.30 queues a channel's advertisement to a connected client before
it records the channel as advertised to that client, so a client quick enough to subscribe in
between is refused (seen once in the protocol runs: a channel the bridge created while the
client was connected). Foxglove itself shows that error and the panel stays empty until the
topic is chosen again; a test client retries, as a user would. A channel the server never
advertised is not retried.
"""

from __future__ import annotations

import asyncio
import json
import re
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
    _advertised(ws).update(c["id"] for c in channels.values())
    return info, channels


def _advertised(ws) -> set[int]:
    if not hasattr(ws, "swarm_advertised"):
        ws.swarm_advertised, ws.swarm_subscriptions = set(), {}
    return ws.swarm_advertised


async def subscribe(ws, subscriptions: dict[int, int]) -> None:
    """Subscribe (subscription id -> channel id); remembered, to be sent again if refused."""
    _advertised(ws)
    ws.swarm_subscriptions.update(subscriptions)
    await ws.send(json.dumps({"op": "subscribe", "subscriptions": [
        {"id": sub_id, "channelId": channel_id} for sub_id, channel_id in subscriptions.items()]}))


REFUSED = re.compile(r"Unknown channel ID: (\d+)")


async def _resubscribe_if_refused(ws, text: str) -> None:
    msg = json.loads(text)
    if msg.get("op") == "advertise":  # a channel the server created since the handshake
        _advertised(ws).update(c["id"] for c in msg["channels"])
    found = REFUSED.search(str(msg.get("message", ""))) if msg.get("op") == "status" else None
    if found is None or int(found.group(1)) not in _advertised(ws):
        return
    again = {s: c for s, c in ws.swarm_subscriptions.items() if c == int(found.group(1))}
    if again:
        await subscribe(ws, again)


async def messages(ws, sub_id: int, count: int,
                   timeout_s: float = 30.0) -> list[tuple[int, bytes]]:
    """`count` message frames of subscription `sub_id`: (log time, payload)."""
    got = []
    deadline = time.monotonic() + timeout_s
    while len(got) < count:
        frame = await asyncio.wait_for(ws.recv(), max(0.1, deadline - time.monotonic()))
        if isinstance(frame, str):
            await _resubscribe_if_refused(ws, frame)
        elif frame[0] == MESSAGE_DATA:
            sid, log_time = struct.unpack_from("<IQ", frame, 1)
            if sid == sub_id:
                got.append((log_time, frame[13:]))
    return got
