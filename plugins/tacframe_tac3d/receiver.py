"""Reassembly and the UDP receiver, robust where the vendor SDK is fragile (spec, last section).

- Frames are keyed by (source address, serial), so two senders' serials never mix.
- Chunks join in index order; completion counts *distinct* indices; duplicates are counted.
- A bad datagram is counted by reason and dropped; nothing a datagram holds can stop the thread.
- Pending frames are bounded by count (``max_pending``) and by age (``max_age_s``).
- Only the newest complete frame per SN is kept. A frame replaced before anyone read it is
  counted as *superseded*; one that completes after a newer one as *out_of_order*, and dropped.
"""
from __future__ import annotations

import socket
import threading
import time
from collections import Counter, OrderedDict
from dataclasses import dataclass, field

from tacframe_tac3d import wire


@dataclass
class _Pending:
    pkt_num: int
    started: float
    head: bytes | None = None
    chunks: dict = field(default_factory=dict)


class Reassembler:
    def __init__(self, max_pending: int = 64, max_age_s: float = 1.0):
        self.max_pending, self.max_age_s = max_pending, max_age_s
        self.pending: OrderedDict = OrderedDict()
        self.decoder = wire.HeadDecoder()
        self.counts = Counter()
        self.malformed = Counter()
        self.newest: dict[str, wire.Frame] = {}     # SN -> newest complete frame
        self.unread: dict[str, bool] = {}
        self._newest_index: dict[str, int] = {}

    def feed(self, data: bytes, source: tuple, now: float) -> wire.Frame | None:
        """One datagram; returns a frame when this datagram completed one."""
        self.counts["datagrams"] += 1
        try:
            serial, pkt_num, idx, payload = wire.parse_datagram(data)
        except wire.Malformed as exc:
            self.malformed[exc.reason] += 1
            return None
        key = (source, serial)
        p = self.pending.get(key)
        if p is not None and p.pkt_num != pkt_num:
            self.malformed["inconsistent_pkt_num"] += 1
            return None
        if p is None:
            self._expire(now)
            p = self.pending[key] = _Pending(pkt_num, now)
            if len(self.pending) > self.max_pending:
                self.pending.popitem(last=False)
                self.counts["dropped_incomplete"] += 1
        if idx == 0:
            if p.head is not None:
                self.counts["duplicates"] += 1
                return None
            p.head = bytes(payload)
        else:
            if idx in p.chunks:
                self.counts["duplicates"] += 1
                return None
            p.chunks[idx] = payload.tobytes()
        if p.head is None or len(p.chunks) < pkt_num:
            return None
        del self.pending[key]
        blob = b"".join(p.chunks[i] for i in range(1, pkt_num + 1))
        try:
            top, layout = self.decoder.decode(p.head)
            frame = wire.decode_frame(top, layout, blob)
        except wire.Malformed as exc:
            self.malformed[exc.reason] += 1
            return None
        frame.source, frame.serial = source, serial
        self.counts["frames_completed"] += 1
        prev = self._newest_index.get(frame.sn)
        if prev is not None and prev - 1000 < frame.index <= prev:   # (a jump back is a restart)
            self.counts["out_of_order"] += 1          # completed after a newer one: dropped
            return None
        if self.unread.get(frame.sn):
            self.counts["superseded"] += 1            # the newer frame replaces one never read
        self.newest[frame.sn] = frame
        self.unread[frame.sn] = True
        self._newest_index[frame.sn] = frame.index
        return frame

    def _expire(self, now: float) -> None:
        while self.pending:
            key, p = next(iter(self.pending.items()))
            if now - p.started <= self.max_age_s:
                break
            self.pending.popitem(last=False)
            self.counts["dropped_incomplete"] += 1

    def stats(self) -> dict:
        out = {k: self.counts.get(k, 0) for k in ("datagrams", "frames_completed",
                                                  "dropped_incomplete", "superseded", "out_of_order",
                                                  "duplicates")}
        out["dropped_malformed"] = dict(self.malformed)
        out["pending"] = len(self.pending)
        return out


class Receiver:
    """A bound UDP socket and its reader thread, shared by every driver on one (address, port)."""

    _shared: dict[tuple, "Receiver"] = {}
    _lock = threading.Lock()

    @classmethod
    def acquire(cls, address: str, port: int, **kw) -> "Receiver":
        with cls._lock:
            r = cls._shared.get((address, port))
            if r is None:
                r = cls._shared[(address, port)] = Receiver(address, port, **kw)
            r.users += 1
            return r

    def release(self) -> None:
        with self._lock:
            self.users -= 1
            if self.users <= 0:
                self._shared.pop((self.address, self.port), None)
                self.close()

    def __init__(self, address: str, port: int, max_pending: int = 64, max_age_s: float = 1.0):
        self.address, self.port = address, port
        self.users = 0
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind((address, port))
        self.sock.settimeout(0.1)
        self.port = self.sock.getsockname()[1]          # port 0 means "any free one"
        self.reasm = Reassembler(max_pending, max_age_s)
        self.frames_lock = threading.Lock()
        self.errors = Counter()
        self.last_frame_t: dict[str, float] = {}
        self._stop = threading.Event()
        self.thread = threading.Thread(target=self._run, name=f"tac3d-rx-{port}", daemon=True)
        self.thread.start()

    def _run(self) -> None:
        while not self._stop.is_set():
            try:
                data, addr = self.sock.recvfrom(65535)
            except socket.timeout:
                continue
            except OSError:
                if self._stop.is_set():
                    break
                self.errors["socket"] += 1
                continue
            try:
                now = time.monotonic()
                with self.frames_lock:
                    frame = self.reasm.feed(data, addr, now)
                    if frame is not None:
                        self.last_frame_t[frame.sn] = now
            except Exception as exc:    # never let the thread die on a datagram
                self.errors[type(exc).__name__] += 1

    def newest(self, sn: str | None) -> wire.Frame | None:
        with self.frames_lock:
            if sn is None:
                if not self.reasm.newest:
                    return None
                sn = max(self.reasm.newest, key=lambda s: self.last_frame_t.get(s, 0.0))
            frame = self.reasm.newest.get(sn)
            if frame is not None:
                self.reasm.unread[sn] = False
            return frame

    def send(self, command: bytes, sn: str | None) -> tuple:
        frame = self.newest(sn)
        if frame is None:
            raise LookupError(f"no frame from {sn or 'any sensor'} has arrived on "
                              f"{self.address}:{self.port}, so there is nowhere to send to")
        self.sock.sendto(command, frame.source)
        return frame.source

    def stats(self) -> dict:
        with self.frames_lock:
            s = self.reasm.stats()
        s["thread_errors"] = dict(self.errors)
        return s

    def close(self) -> None:
        self._stop.set()
        try:
            self.sock.close()
        finally:
            self.thread.join(timeout=1.0)
