"""Where MuJoCo's own step goes while the hand holds an object: an example episode runs until
physics step N, its state is copied, and from that state ``mj_step`` is timed as the plugin
sets it up, then with one solver setting changed at a time, and then stage by stage through
MuJoCo's own timers (``mujoco.set_mjcb_time``, whose callback adds about a microsecond to each
stage it times). One core; the episode's outcome does not matter here, only its contacts.

Usage: python benchmarks/mujoco_step.py [--scenario contact] [--object stapler] [--at 3000]
       [--steps 2000]
Prints the contacts and constraint rows at that step, µs per step for each setting, and µs per
call for each of MuJoCo's timed stages.
"""
import argparse
import copy
import time

import mujoco

from tacframe import config
from tacframe.bench_engines import engine_configs
from tacframe.host import Host
from tacframe.method.params import PHASE_PARAMS, TASK_PARAMS
from tacframe.plugins import default_manager
from tacframe_mujoco.world import MuJoCoWorld

import machine

# (label, change to the model's options) against the plugin's own.
SETTINGS = [
    ("as the plugin sets it", lambda o: None),
    ("20 solver iterations", lambda o: setattr(o, "iterations", 20)),
    ("tolerance 1e-5", lambda o: setattr(o, "tolerance", 1e-5)),
    ("pyramidal cone", lambda o: setattr(o, "cone", int(mujoco.mjtCone.mjCONE_PYRAMIDAL))),
    ("dense Jacobian", lambda o: setattr(o, "jacobian", int(mujoco.mjtJacobian.mjJAC_DENSE))),
    ("no contacts", lambda o: setattr(o, "disableflags", o.disableflags
                                      | int(mujoco.mjtDisableBit.mjDSBL_CONTACT))),
]


def snapshot(scenario: str, obj: str, at: int):
    """The model and a copy of its data at physics step ``at`` of the example episode."""
    taken, inner, count = {}, MuJoCoWorld._physics_step, [0]

    def step(self):
        count[0] += 1
        if count[0] == at:
            d = mujoco.MjData(self.model)
            mujoco.mj_copyData(d, self.model, self.data)
            taken["model"], taken["data"] = self.model, d
        inner(self)
    MuJoCoWorld._physics_step = step
    try:
        m = default_manager()
        cfg = config.load(engine_configs("mujoco")[scenario], m.registry, [f"world.object={obj}"],
                          task_params=TASK_PARAMS, phase_params=PHASE_PARAMS)
        Host(cfg, m, quiet=True).run()
    finally:
        MuJoCoWorld._physics_step = inner
    if not taken:
        raise SystemExit(f"the episode ended after {count[0]} physics steps, before step {at}")
    return taken["model"], taken["data"]


def time_steps(model, data, steps: int, change=lambda o: None) -> tuple[float, int]:
    """µs per ``mj_step`` over ``steps`` steps from ``data``'s state, with ``change`` applied
    to a copy of the model's options; and the solver's iterations in the last step."""
    m = copy.deepcopy(model)
    change(m.opt)
    d = mujoco.MjData(m)
    mujoco.mj_copyData(d, model, data)
    t0 = time.perf_counter()
    for _ in range(steps):
        mujoco.mj_step(m, d)
    return (time.perf_counter() - t0) / steps * 1e6, int(d.solver_niter[0])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenario", default="contact", choices=("air", "contact"))
    ap.add_argument("--object", default="stapler")
    ap.add_argument("--at", type=int, default=3000, help="the physics step to copy the state at")
    ap.add_argument("--steps", type=int, default=2000)
    args = ap.parse_args()
    machine.start()
    model, data = snapshot(args.scenario, args.object, args.at)
    print(f"MuJoCo {mujoco.__version__}, {args.scenario} {args.object} at step {args.at}: "
          f"{data.ncon} contacts, {data.nefc} constraint rows, time step "
          f"{model.opt.timestep * 1e3:.4f} ms")
    for label, change in SETTINGS:
        us, niter = time_steps(model, data, args.steps, change)
        print(f"  {label}: {us:.1f} µs a step (solver iterations in the last: {niter})")
    mujoco.set_mjcb_time(lambda: time.perf_counter() * 1e6)
    try:
        d = mujoco.MjData(model)
        mujoco.mj_copyData(d, model, data)       # the timers too: counted from the copy on
        before = [(d.timer[i].duration, d.timer[i].number) for i in range(len(d.timer))]
        for _ in range(args.steps):
            mujoco.mj_step(model, d)
    finally:
        mujoco.set_mjcb_time(None)
    print("  MuJoCo's timers, µs a call:")
    for i, name in enumerate(mujoco.mjTIMERSTRING):
        duration, number = d.timer[i].duration - before[i][0], d.timer[i].number - before[i][1]
        if number:
            print(f"    {name}: {duration / number:.2f}")


if __name__ == "__main__":
    main()
