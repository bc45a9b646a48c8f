"""``tacframe probe``: open each configured driver, read a few samples, close, report.

Accepts a config that names only some roles. In a simulated world the clock is advanced one
period between samples; on hardware each sample waits for new data up to a timeout.
"""
from __future__ import annotations

import time

import numpy as np

from tacframe.config import Config
from tacframe.errors import TacframeError
from tacframe.interfaces import ReportsGrasp, SteppedWorld
from tacframe.method.features import sensor_features, shear_ratio
from tacframe.registry import Registry
from tacframe.rig import Rig


def _tactile_sample(frame) -> dict:
    """One frame as probe reports it: the markers, S1 and S2, and where the patch lies and how
    much of its load it carries as shear (tacframe.method.features.shear_ratio)."""
    f = sensor_features(frame)
    d = frame.displacements_mm[frame.valid]
    mean = np.nanmean(d, axis=0) if d.size else np.full(3, np.nan)
    return {"index": frame.frame_index, "timestamp_s": frame.timestamp_s,
            "markers": frame.marker_count, "valid": int(frame.valid.sum()),
            "mean_displacement_mm": [float(x) for x in mean],
            "S1_mm": [float(x) for x in f.s1_mm], "S2_mm": f.s2_mm,
            "contact_markers": f.contact_count,
            "patch_centre_mm": [float(x) for x in f.centroid_mm[:2]],
            "shear_ratio": shear_ratio(f)}


def _sample(kind: str, driver, last):
    if kind == "tactile":
        frame = driver.read()
        if frame is None or (last is not None and frame.frame_index == last):
            return None, last
        return _tactile_sample(frame), frame.frame_index
    if kind == "gripper":
        s = driver.state()
        return {"force_n": s.force_n, "opening_mm": s.opening_mm, "fault": s.fault,
                "timestamp_s": s.timestamp_s}, None
    if kind == "arm":
        p = driver.pose()
        return {"position_m": [float(x) for x in p.position_m],
                "rotation": np.asarray(p.rotation).round(6).tolist(), "fault": p.fault,
                "timestamp_s": p.timestamp_s}, None
    if kind == "pose":
        s = driver.read()
        if s is None or (last is not None and s.timestamp_s == last):
            return None, last
        return {"rotation": np.asarray(s.rotation).round(6).tolist(), "slip_mm": s.slip_mm,
                "reliable": s.reliable, "timestamp_s": s.timestamp_s}, s.timestamp_s
    return None, None


def probe(cfg: Config, registry: Registry, frames: int, timeout_s: float = 2.0) -> dict:
    rig = Rig(cfg, registry)
    report: dict = {"ok": True, "drivers": {}}
    try:
        rig.build()
        failed = rig.open(keep_going=True)      # a driver that fails is reported, not fatal
        world = rig.world if "world" not in failed else None
        # The grasp a simulated world planned, refused or not: the plan and its margins.
        if isinstance(rig.world, ReportsGrasp) and (grasp := rig.world.grasp_report()) is not None:
            report["grasp"] = grasp
        stepped = isinstance(world, SteppedWorld)
        period = 1.0 / cfg.host["rate_hz"]
        entries = {rc.role: {"driver": rc.driver, "kind": rc.kind, "samples": []}
                   for rc in cfg.roles.values()}
        for role, err in failed.items():
            entries[role]["error"] = ("not opened: the world did not open"
                                      if role != "world" and "world" in failed
                                      else f"failed to open: {err}")
            report["ok"] = False
        roles = [rc for rc in cfg.roles.values() if rc.kind != "world" and rc.role not in failed]
        last = {rc.role: None for rc in roles}
        for _ in range(frames):
            deadline = time.monotonic() + timeout_s
            pending = {rc.role for rc in roles}
            while pending:
                if stepped:
                    world.advance(period)
                for rc in roles:
                    if rc.role not in pending:
                        continue
                    s, last[rc.role] = _sample(rc.kind, rig.drivers[rc.role], last[rc.role])
                    if s is not None:
                        entries[rc.role]["samples"].append(s)
                        pending.discard(rc.role)
                if pending and not stepped:
                    if time.monotonic() > deadline:
                        for role in pending:
                            entries[role]["error"] = f"no new sample within {timeout_s} s"
                            report["ok"] = False
                        break
                    time.sleep(0.002)
                if stepped and time.monotonic() > deadline:
                    break
            if any("error" in entries[rc.role] for rc in roles):
                break
        for rc in roles:
            counters = getattr(rig.drivers[rc.role], "counters", None)
            if callable(counters):
                entries[rc.role]["counters"] = counters()
        report["drivers"] = {role: e for role, e in entries.items()
                             if cfg.roles[role].kind != "world" or "error" in e}
    except TacframeError as exc:
        report["ok"], report["error"] = False, str(exc)
        raise
    finally:
        rig.close()
    return report
