import sys, math, numpy as np, pybullet as pb
from tacframe import config
from tacframe.plugins import default_manager
from tacframe.rig import Rig
from tacframe.method.params import TASK_PARAMS, PHASE_PARAMS
from tacframe.geometry import rotvec_from_matrix
m = default_manager()
obj, scen, force = sys.argv[1], sys.argv[2], float(sys.argv[3])
cfg = config.load(f"examples/sim-{scen}.yaml", m.registry, [f"world.object={obj}", f"task.scenario={scen}"], task_params=TASK_PARAMS, phase_params=PHASE_PARAMS)
rig = Rig(cfg, m.registry); rig.build(); rig.open()
w = rig.world; g = rig.get("gripper"); pose = rig.get("pose"); sens = [d for _, d in rig.tactile()]
R0 = pose.read().rotation
g.set_force(force)
for k in range(int(sys.argv[4]) if len(sys.argv) > 4 else 60):
    w.advance(1/30)
    s = pose.read(); ang = math.degrees(rotvec_from_matrix(s.rotation @ R0.T)[1])
    f = sens[0].read(); st = g.state()
    cps = pb.getContactPoints(bodyA=w.object_body, bodyB=w.hand, linkIndexB=0, physicsClientId=w.client)
    if k % 6 == 0:
        d = f.displacements_mm; inc = d[:, 2] < -0.02
        print(f"t={w.time_s:.2f} ang={ang:6.2f} slip={s.slip_mm:5.2f} F={st.force_n:5.2f} open={st.opening_mm:5.1f} ncp={len(cps)} "
              f"contact={inc.sum()} S1t={np.abs(d[inc,:2]).mean() if inc.any() else 0:.3f} maxd={np.abs(d[:, :2]).max():.3f} stuck={f.extras['stuck_fraction']:.2f}")
rig.close()
