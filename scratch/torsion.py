import sys, math, numpy as np, pybullet as pb
from tacframe import config
from tacframe.plugins import default_manager
from tacframe.rig import Rig
from tacframe.method.params import TASK_PARAMS, PHASE_PARAMS
from tacframe.geometry import rotvec_from_matrix
m = default_manager()
obj, F = sys.argv[1], float(sys.argv[2])
for T in [0.005, 0.01, 0.02, 0.04, 0.08, 0.16]:
    cfg = config.load("examples/sim-air.yaml", m.registry, [f"world.object={obj}", f"world.grasp_force_n={F}"], task_params=TASK_PARAMS, phase_params=PHASE_PARAMS)
    rig = Rig(cfg, m.registry); rig.build(); rig.open()
    w = rig.world; pose = rig.get("pose"); g = rig.get("gripper")
    pb.setGravity(0, 0, 0, physicsClientId=w.client)
    R0 = pose.read().rotation
    w.disturbances.append(__import__('tacframe_pybullet.world', fromlist=['x']).Disturbance("constant", np.zeros(3), np.array([0, T, 0]), 0, 1e9, 1, 0))
    w.advance(0.5)
    ang = math.degrees(rotvec_from_matrix(pose.read().rotation @ R0.T)[1])
    cps = pb.getContactPoints(bodyA=w.object_body, bodyB=w.hand, linkIndexB=0, physicsClientId=w.client)
    print(f"{obj} F={F} T={T*1000:.0f} Nmm -> {ang:7.2f} deg after 0.5 s; points {[tuple(np.round(np.array(c[6])*1000,1)) for c in cps]}")
    rig.close()
