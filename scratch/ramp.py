import sys, math, numpy as np, pybullet as pb
from tacframe import config
from tacframe.plugins import default_manager
from tacframe.rig import Rig
from tacframe.method.params import TASK_PARAMS, PHASE_PARAMS
from tacframe.geometry import rotvec_from_matrix
m = default_manager()
obj, rate = sys.argv[1], float(sys.argv[2])
cfg = config.load("examples/sim-air.yaml", m.registry, [f"world.object={obj}"], task_params=TASK_PARAMS, phase_params=PHASE_PARAMS)
rig = Rig(cfg, m.registry); rig.build(); rig.open()
w = rig.world; g = rig.get("gripper"); pose = rig.get("pose")
R0 = pose.read().rotation; F = 10.0
for k in range(300):
    F = max(0.5, F - rate); g.set_force(F); w.advance(1/30)
    ang = math.degrees(rotvec_from_matrix(pose.read().rotation @ R0.T)[1])
    fl = sum(c[9] for c in pb.getContactPoints(bodyA=w.object_body, bodyB=w.hand, linkIndexB=0, physicsClientId=w.client))
    fr = sum(c[9] for c in pb.getContactPoints(bodyA=w.object_body, bodyB=w.hand, linkIndexB=1, physicsClientId=w.client))
    if k % 10 == 0 or abs(ang) > 5: print(f"t={w.time_s:.2f} F={F:.2f} ang={ang:.2f} left={fl:.2f} right={fr:.2f} slip={pose.read().slip_mm:.1f}")
    if abs(ang) > 5: break
