"""A Tac3D-compatible sender for testing without a sensor: ``tacframe tac3d send``.

It streams frames in the vendor's wire format at a rate, from synthetic patterns, and listens on
its socket for ``$C`` (zero: the current deformation becomes the reference) and ``$Q`` (stop), as
the sensor program does.
"""
from __future__ import annotations

import math
import socket
import time

import numpy as np

from tacframe_tac3d import wire

PATTERNS = ("shear", "twist", "press", "still")


def grid(rows: int = 20, cols: int = 20, pitch_mm: float = 1.2) -> np.ndarray:
    xs = (np.arange(cols) - (cols - 1) / 2) * pitch_mm
    ys = (np.arange(rows) - (rows - 1) / 2) * pitch_mm
    xx, yy = np.meshgrid(xs, ys)
    return np.column_stack([xx.ravel(), yy.ravel(), np.zeros(rows * cols)])


def pattern(name: str, t_s: float, ref: np.ndarray, amplitude: float = 0.3) -> np.ndarray:
    """Displacements (N, 3) in mm at time t for a named pattern."""
    d = np.zeros_like(ref)
    s = math.sin(2 * math.pi * 0.5 * t_s)
    r = np.hypot(ref[:, 0], ref[:, 1])
    contact = r < 8.0
    if name == "still":
        return d
    d[contact, 2] = -0.2 * (1 - (r[contact] / 8.0) ** 2)
    if name == "shear":
        d[contact, 0] = amplitude * s
    elif name == "twist":
        phi = amplitude / 10.0 * s
        d[contact, 0] = -phi * ref[contact, 1]
        d[contact, 1] = phi * ref[contact, 0]
    elif name == "press":
        cx = 5.0 * s
        rr = np.hypot(ref[:, 0] - cx, ref[:, 1])
        d[:, 2] = -np.clip(0.5 * (1 - (rr / 6.0) ** 2), 0, None)
    return d


class Sender:
    def __init__(self, target: tuple, sn: str, bind: tuple = ("127.0.0.1", 0), start_index: int = 0):
        self.target, self.sn = target, sn
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(bind)
        self.sock.setblocking(False)
        self.index, self.serial = start_index, 0
        self.ref = grid()
        self.offset = np.zeros_like(self.ref)         # what $C subtracts
        self.commands: list[bytes] = []
        self.stopped = False

    def frame_fields(self, disp: np.ndarray) -> dict:
        d = disp - self.offset
        forces = np.column_stack([0.1 * d[:, :2], -0.4 * d[:, 2]])
        return {"3D_Positions": self.ref + disp, "3D_Displacements": d, "3D_Forces": forces,
                "3D_ResultantForce": forces.sum(axis=0, keepdims=True),
                "3D_ResultantMoment": np.zeros((1, 3))}

    def send_frame(self, disp: np.ndarray, timestamp: float, extra: dict | None = None) -> int:
        fields = self.frame_fields(disp)
        if extra:
            fields.update(extra)
        grams = wire.encode_frame(self.sn, self.index, timestamp, fields, self.serial)
        for g in grams:
            self.sock.sendto(g, self.target)
        self.index += 1
        self.serial += 1
        return len(grams)

    def poll_commands(self, disp: np.ndarray) -> None:
        while True:
            try:
                data, _ = self.sock.recvfrom(64)
            except (BlockingIOError, InterruptedError):
                return
            self.commands.append(data)
            if data == b"$C":
                self.offset = disp.copy()
            elif data == b"$Q":
                self.stopped = True

    def run(self, pattern_name: str, rate_hz: float, seconds: float) -> int:
        t0 = time.monotonic()
        sent = 0
        period = 1.0 / rate_hz
        while not self.stopped:
            t = time.monotonic() - t0
            if t >= seconds:
                break
            disp = pattern(pattern_name, t, self.ref)
            self.poll_commands(disp)
            self.send_frame(disp, t)
            sent += 1
            time.sleep(max(0.0, t0 + sent * period - time.monotonic()))
        return sent

    def replay(self, frames: list, rate_hz: float) -> int:
        """Stream recorded frames (positions and displacements per frame) at a rate."""
        t0 = time.monotonic()
        for k, (pos, disp) in enumerate(frames):
            self.poll_commands(disp)
            if self.stopped:
                return k
            self.ref = pos - disp
            self.send_frame(disp, time.monotonic() - t0)
            time.sleep(max(0.0, t0 + (k + 1) / rate_hz - time.monotonic()))
        return len(frames)

    def close(self) -> None:
        self.sock.close()
