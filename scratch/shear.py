import sys, math, numpy as np, pybullet as pb
from tacframe import config
from tacframe.plugins import default_manager
from tacframe.rig import Rig
from tacframe.method.params import TASK_PARAMS, PHASE_PARAMS
from tacframe.method.features import sensor_features
from tacframe_pybullet.world import Disturbance, R_HC
m = default_manager()
obj = sys.argv[1]; fz = float(sys.argv[2])
cfg = config.load("examples/sim-air.yaml", m.registry, [f"world.object={obj}", "tactile.left.noise_mm=0", "tactile.right.noise_mm=0"], task_params=TASK_PARAMS, phase_params=PHASE_PARAMS)
rig = Rig(cfg, m.registry); rig.build(); rig.open()
w = rig.world
pb.setGravity(0,0,0, physicsClientId=w.client)
w.disturbances.append(Disturbance("constant", np.array([0,0,fz]), np.zeros(3), 0, 1e9, 1, 0))
w.advance(0.3)
for role, s in rig.tactile():
    f = s.read(); sf = sensor_features(f)
    side = s.side
    print(role, "S1_C", np.round(sf.s1_mm,4), "S1_H", np.round(R_HC[side] @ sf.s1_mm, 4), "Fn", round(f.extras["normal_force_n"],2))
    for cp in pb.getContactPoints(bodyA=w.object_body, bodyB=w.hand, linkIndexB=side, physicsClientId=w.client)[:2]:
        print("   n_onB", np.round(cp[7],2), "f1", round(cp[10],3), np.round(cp[11],2), "f2", round(cp[12],3), np.round(cp[13],2))
