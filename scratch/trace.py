import sys, math, numpy as np
import tacframe
from tacframe import config
from tacframe.plugins import default_manager
from tacframe.host import Host
from tacframe.method.params import TASK_PARAMS, PHASE_PARAMS
from tacframe.geometry import rotvec_from_matrix
m = default_manager()
scen, obj = sys.argv[1], sys.argv[2]
every = int(sys.argv[3]) if len(sys.argv) > 3 else 5
cfg = config.load(scen if scen.endswith(".yaml") else f"examples/sim-{scen}.yaml", m.registry, [f"world.object={obj}"] + sys.argv[4:], task_params=TASK_PARAMS, phase_params=PHASE_PARAMS)
class Obs:
    R0 = None
    @tacframe.hookimpl
    def tacframe_cycle(self, record):
        if self.R0 is None: self.R0 = record.pose.rotation
        ang = math.degrees(rotvec_from_matrix(record.pose.rotation @ self.R0.T)[1])
        c = record.command
        if record.cycle % every == 0 and c is not None:
            f = c.features
            print(f"t={record.t_s:5.2f} ang={ang:6.1f} slip={record.pose.slip_mm:5.1f} Fcmd={c.grip_force_n:5.2f} Fmeas={record.grip.force_n:5.2f} "
                  f"|S1|={f.slip_mm:.3f} S2={f.s2_mm:+.3f} L={c.loss:+.4f} plan={c.plan[0]} q={np.round(c.parts['q'],3)} pos={np.round(record.arm.position_m*1000,1)}")
h = Host(cfg, m, observers=[Obs()], quiet=True)
r = h.run(); print(r["outcome"], r["reason"])
