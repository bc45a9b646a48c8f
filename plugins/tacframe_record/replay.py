"""``tacframe replay PATH.mcap``: re-run the controller on the recorded frames and states.

Each cycle's controller command is recomputed from the recorded tactile frames, gripper state and
arm pose (the only things the controller reads) and compared with the recorded one, bit for bit.
With ``--set`` the recorded task can be changed, to see how a controller change alters decisions.
"""
from __future__ import annotations

import numpy as np

from tacframe import ArmPose, GripperState, TactileFrame
from tacframe.config import apply_overrides
from tacframe.errors import ConfigError
from tacframe.method.controller import Controller, Observation
from tacframe.method.params import PHASE_PARAMS, TASK_PARAMS
from tacframe.config import HOST_PARAMS, SAFETY_PARAMS, validate_task
from tacframe.params import validate_params
from tacframe_record import codec
from tacframe_record.reader import read


def replay(path: str, overrides=()) -> dict:
    topics, complete = read(path)
    if not topics.get("/meta"):
        raise ConfigError("the recording has no /meta message", file=path)
    raw = apply_overrides(topics["/meta"][0]["config"], overrides)
    task = validate_task(raw.get("task") or {}, TASK_PARAMS, PHASE_PARAMS)
    safety = validate_params(SAFETY_PARAMS, raw.get("safety") or {}, "safety")
    host = validate_params(HOST_PARAMS, raw.get("host") or {}, "host")
    tactile = raw.get("tactile") or {}
    R_HC = [np.asarray(tactile[n].get("R_HC", np.eye(3)), float) for n in tactile]
    roles = [f"tactile.{n}" for n in tactile]
    frames = {k: v for k, v in topics.items() if k.startswith("/tactile/")}
    period = 1.0 / host["rate_hz"]
    commands = topics.get("/command", [])
    grips, arms = topics.get("/state/gripper", []), topics.get("/state/arm", [])
    by_sensor = {k: iter(v) for k, v in frames.items()}
    ctrl, phase_index = None, None
    mismatches, compared, first = 0, 0, None
    for i, cmd in enumerate(commands):
        fr = []
        for role in roles:
            m = next(by_sensor[f"/tactile/{role}"])
            fr.append(TactileFrame(m["sensor_id"], m["frame_index"], m["timestamp_s"],
                                   codec.unpack(m["positions_mm"]),
                                   codec.unpack(m["displacements_mm"]), codec.unpack(m["valid"]),
                                   contact=codec.unpack(m.get("contact")),
                                   normals=codec.unpack(m.get("normals"))))
        if cmd["phase"] != phase_index:
            phase_index = cmd["phase"]
            ctrl = Controller(task["phases"][phase_index], period, R_HC, tuple(safety["grip_force_n"]),
                              safety["max_rotation_deg_per_cycle"], safety["max_speed_m_s"])
        if cmd["hold"]:
            continue
        g, a = grips[i], arms[i]
        obs = Observation(cmd["t_s"], fr, GripperState(g["opening_mm"], g["force_n"], g["timestamp_s"]),
                          ArmPose(np.array(a["position_m"]), np.array(a["rotation"]).reshape(3, 3),
                                  a["timestamp_s"]))
        c = ctrl.step(obs)
        compared += 1
        same = (c.grip_force_n == cmd["force_n"]
                and codec.vec(c.translate_m) == cmd["translate_m"]
                and codec.vec(c.rotate_rpy_rad) == cmd["rotate_rpy_rad"])
        if not same:
            mismatches += 1
            if first is None:
                first = {"cycle": cmd["cycle"], "t_s": cmd["t_s"],
                         "recorded": {k: cmd[k] for k in ("force_n", "translate_m", "rotate_rpy_rad")},
                         "replayed": {"force_n": c.grip_force_n, "translate_m": codec.vec(c.translate_m),
                                      "rotate_rpy_rad": codec.vec(c.rotate_rpy_rad)}}
    return {"cycles": len(commands), "compared": compared, "mismatches": mismatches,
            "first_divergence": first, "complete": complete}
