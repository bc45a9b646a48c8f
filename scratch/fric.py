import sys, numpy as np, pybullet as pb
from tacframe import config
from tacframe.plugins import default_manager
from tacframe.rig import Rig
from tacframe.method.params import TASK_PARAMS, PHASE_PARAMS
from tacframe_pybullet.world import Disturbance
m = default_manager()
obj = sys.argv[1]
for fz in [float(x) for x in sys.argv[2:]]:
    cfg = config.load("examples/sim-air.yaml", m.registry, [f"world.object={obj}", "world.solver_iterations=60"], task_params=TASK_PARAMS, phase_params=PHASE_PARAMS)
    rig = Rig(cfg, m.registry); rig.build(); rig.open(); w = rig.world; pose = rig.get("pose")
    pb.setGravity(0,0,0, physicsClientId=w.client)
    w.disturbances.append(Disturbance("constant", np.array([0,0,fz]), np.zeros(3), 0.5, 1e9, 1, 0))
    w.advance(0.5); s0 = pose.read().slip_mm; w.advance(0.5)
    lat = [sum(np.linalg.norm(c[10]*np.array(c[11])+c[12]*np.array(c[13])) for c in pb.getContactPoints(bodyA=w.object_body, bodyB=w.hand, linkIndexB=s, physicsClientId=w.client)) for s in (0,1)]
    print(obj, "push", fz, "slip mm", round(pose.read().slip_mm,2), "lateral per pad", np.round(lat,2), "dyn", pb.getDynamicsInfo(w.object_body,-1,physicsClientId=w.client)[1])
    rig.close()
