"""A plain WebSocket client of the Foxglove protocol (``foxglove.websocket.v1``): what the live
view's tests and ``scripts/bench_graph.py --viz both`` connect with.

The pinned foxglove-sdk (0.30.3) serves the protocol under its current name,
``foxglove.sdk.v1`` (the same messages; the Foxglove app offers both names), and refuses a
handshake offering only the old one; this client offers both (:data:`SUBPROTOCOLS`), as the
app does, and :attr:`FoxgloveClient.subprotocol` says which the server chose.

Only what a check needs, on the ``websockets`` library's synchronous client: the JSON control
messages (``serverInfo``, ``advertise``, ``subscribe``) and the binary ``messageData`` (opcode
1: uint32 subscription id, uint64 log time [ns], payload) and ``time`` (opcode 2) frames.
"""
from __future__ import annotations

import json
import struct
import time
import warnings
from dataclasses import dataclass, field
from typing import Any

from websockets.sync.client import ClientConnection, connect
from websockets.typing import Subprotocol

SUBPROTOCOL = "foxglove.websocket.v1"
#: What the client offers: the protocol's first name and its current one (foxglove-sdk >= 0.x).
SUBPROTOCOLS = (SUBPROTOCOL, "foxglove.sdk.v1")


@dataclass
class Received:
    """What the client has seen so far."""

    server_info: dict[str, Any] | None = None
    channels: dict[int, dict[str, Any]] = field(default_factory=dict)  # id -> advertised channel
    messages: dict[str, list[tuple[int, bytes]]] = field(default_factory=dict)  # topic -> (log time, CDR)
    times: list[int] = field(default_factory=list)

    def topic_ids(self) -> dict[str, int]:
        return {c["topic"]: cid for cid, c in self.channels.items()}


class FoxgloveClient:
    """Connects (retrying until ``timeout``), then reads frames into :attr:`received`."""

    def __init__(self, url: str, timeout: float = 60.0, subprotocols: tuple[str, ...] = SUBPROTOCOLS) -> None:
        deadline = time.monotonic() + timeout
        while True:
            try:
                with warnings.catch_warnings():  # websockets 17 prefers a with block; the tests close it
                    warnings.simplefilter("ignore", DeprecationWarning)
                    offered = [Subprotocol(s) for s in subprotocols]
                    self.ws: ClientConnection = connect(url, subprotocols=offered, open_timeout=5, max_size=None)
                break
            except (OSError, TimeoutError):
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.2)
        self.received = Received()
        self._subs: dict[int, str] = {}  # subscription id -> topic

    @property
    def subprotocol(self) -> str | None:
        return self.ws.subprotocol

    @property
    def closed(self) -> bool:
        """The connection is closed (by the server when the run ended, or by :meth:`close`):
        :meth:`read` then returns False at once."""
        return self.ws.state.name == "CLOSED"

    def read(self, timeout: float) -> bool:
        """Read one frame (False on timeout or a closed connection)."""
        try:
            frame = self.ws.recv(timeout=timeout)
        except TimeoutError:
            return False
        except Exception:  # noqa: BLE001 - closed by the server (the run ended)
            return False
        r = self.received
        if isinstance(frame, str):
            msg = json.loads(frame)
            if msg.get("op") == "serverInfo":
                r.server_info = msg
            elif msg.get("op") == "advertise":
                for c in msg["channels"]:
                    r.channels[int(c["id"])] = c
            elif msg.get("op") == "unadvertise":
                for cid in msg["channelIds"]:
                    r.channels.pop(int(cid), None)
        elif frame[0] == 1:
            sub, log_time = struct.unpack_from("<IQ", frame, 1)
            r.messages.setdefault(self._subs[sub], []).append((log_time, bytes(frame[13:])))
        elif frame[0] == 2:
            r.times.append(struct.unpack_from("<Q", frame, 1)[0])
        return True

    def read_until(self, done: Any, timeout: float) -> bool:
        """Read until ``done(received)`` is true (True) or ``timeout`` wall seconds passed (False)."""
        deadline = time.monotonic() + timeout
        while not done(self.received):
            left = deadline - time.monotonic()
            if left <= 0 or not self.read(min(left, 1.0)) and self.closed:
                return done(self.received)
        return True

    def subscribe(self, *topics: str) -> None:
        ids = self.received.topic_ids()
        subs = []
        for t in topics:
            sid = len(self._subs) + 1
            self._subs[sid] = t
            subs.append({"id": sid, "channelId": ids[t]})
        self.ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))

    def close(self) -> None:
        self.ws.close()
