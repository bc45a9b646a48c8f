"""What the simulated grasp holds, per built-in object: the push along the pads (through the
centre of mass) and the torque about the pivot axis at which a held object starts to move,
gravity off, grasped at its centre of mass, loads ramped over 2-3 s.

Slide onset: 1 mm of relative motion. Turn onset: 1° of in-hand rotation. The Coulomb figure
next to the slide onset is 2 μ_object μ_pad F (both pads; the glue stick's lengthwise friction is
0.6 of its nominal).

The loads are disturbances (tacframe.sim.disturbances), so the same script measures either engine.

Usage: python benchmarks/grasp_capacity.py [--engine pybullet|mujoco] [--grips 4,10]
                                          [--set world.time_step_s=0.001]...
"""
import argparse

import numpy as np

from tacframe import config
from tacframe.geometry import rotvec_from_matrix
from tacframe.method.params import PHASE_PARAMS, TASK_PARAMS
from tacframe.plugins import default_manager
from tacframe.rig import Rig
from tacframe.sim.disturbances import Disturbance
from tacframe.sim.hand import PAD_FRICTION
from tacframe.bench_engines import engine_configs
from tacframe.sim.objects import BUILTIN


OBJECTS = ("board_eraser", "glue_bottle", "glue_stick", "mouse", "stapler")


def held(m, engine, obj, grip_n, overrides=()):
    cfg = config.load(engine_configs(engine)["air"], m.registry,
                      [f"world.object={obj}", "world.grasp_offset_fraction=0", *overrides],
                      task_params=TASK_PARAMS, phase_params=PHASE_PARAMS)
    rig = Rig(cfg, m.registry)
    rig.build()
    rig.open()
    rig.world.set_gravity((0, 0, 0))
    rig.get("gripper").set_force(grip_n)
    rig.world.advance(0.5)
    return rig


def onset(m, engine, obj, grip_n, kind, top, seconds, overrides=()):
    """The load (N, or N·mm for a torque) at which the held object starts to move."""
    rig = held(m, engine, obj, grip_n, overrides)
    w = rig.world
    ph, Rh = w.hand_pose()
    ramp = Disturbance("constant", np.zeros(3), np.zeros(3), 0.0, 1e9, 1.0, 0.0)
    w.disturbances.append(ramp)
    pos0, R0 = Rh.T @ (w.object_pose()[0] - ph), Rh.T @ w.object_pose()[1]
    found = None
    for k in range(int(seconds / w.dt)):
        load = top * k * w.dt / seconds
        if kind == "push":
            ramp.force_n = load * Rh[:, 0]
        else:
            ramp.torque_nm = load * Rh[:, 1]
        w.advance(w.dt)
        ph, Rh = w.hand_pose()
        if kind == "push":
            moved = np.linalg.norm(Rh.T @ (w.object_pose()[0] - ph) - pos0) > 1e-3
        else:
            moved = np.degrees(np.linalg.norm(rotvec_from_matrix(Rh.T @ w.object_pose()[1] @ R0.T))) > 1.0
        if moved:
            found = load
            break
    rig.close()
    return found


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--engine", default="pybullet")
    ap.add_argument("--grips", default="4,10")
    ap.add_argument("--set", dest="overrides", action="append", default=[], metavar="K=V")
    args = ap.parse_args()
    m = default_manager()
    for grip in (float(g) for g in args.grips.split(",")):
        for obj in OBJECTS:
            spec = BUILTIN[obj]
            mu = spec.friction * PAD_FRICTION * (spec.anisotropic_friction or (1.0,))[0]
            push = onset(m, args.engine, obj, grip, "push", 3.0 * grip, 2.0, args.overrides)
            turn = onset(m, args.engine, obj, grip, "torque", 0.06 * grip, 3.0, args.overrides)
            push_s = f"{push:5.1f} N" if push is not None else "  none"
            turn_s = f"{turn * 1000:6.1f} N·mm" if turn is not None else "   none"
            print(f"{args.engine}: grip {grip:4.1f} N {obj:13s}: slides at {push_s} (Coulomb {2 * mu * grip:5.1f} N), "
                  f"turns at {turn_s}")


if __name__ == "__main__":
    main()
