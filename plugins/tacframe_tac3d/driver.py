"""The ``tac3d`` TactileSensor driver: frames from the shared UDP receiver, converted to tacframe's."""
from __future__ import annotations


import numpy as np

from tacframe import DriverError, SensorTimeout, TactileFrame
from tacframe_tac3d.receiver import Receiver


class Tac3DSensor:
    def __init__(self, params: dict, ctx):
        self.p = params
        self.role = ctx.role
        self.rx: Receiver | None = None
        self._cache_key = None
        self._cache = None

    def open(self) -> None:
        try:
            self.rx = Receiver.acquire(self.p["address"], self.p["port"],
                                       max_pending=self.p["max_pending_frames"],
                                       max_age_s=self.p["max_frame_age_s"])
        except OSError as exc:
            raise DriverError(f"{self.role}: cannot bind {self.p['address']}:{self.p['port']}: "
                              f"{exc}") from None

    def close(self) -> None:
        if self.rx is not None:
            self.rx.release()
            self.rx = None

    def read(self) -> TactileFrame | None:
        f = self.rx.newest(self.p["sn"])
        if f is None:
            return None
        key = (f.sn, f.index, f.serial, f.source)
        if key == self._cache_key:
            return self._cache
        prog = f.fields.get("InitializeProgress")
        if prog is not None and prog != 100:
            return None                               # still initialising: not data
        d = f.fields.get("3D_Displacements")
        if d is None or d.ndim != 2 or d.shape[1] != 3:
            return None                               # unusable for control
        n = d.shape[0]
        pos = f.fields.get("3D_Positions")
        if pos is None or pos.shape != d.shape:
            pos = np.zeros_like(d)
        forces, normals = f.fields.get("3D_Forces"), f.fields.get("3D_Normals")
        valid = np.isfinite(d).all(axis=1) & np.isfinite(pos).all(axis=1)
        frame = TactileFrame(self.role, f.index, f.timestamp, pos, d, valid,
                             forces if forces is not None and forces.shape == d.shape else None,
                             normals if normals is not None and normals.shape == d.shape else None,
                             {"sn": f.sn, "markers": n})
        self._cache_key, self._cache = key, frame
        return frame

    def zero(self) -> None:
        """Send ``$C`` to the program streaming this sensor, as the SDK does."""
        try:
            self.rx.send(b"$C", self.p["sn"])
        except LookupError as exc:
            raise SensorTimeout(f"{self.role}: cannot zero: {exc}") from None

    def counters(self) -> dict:
        return self.rx.stats() if self.rx else {}
