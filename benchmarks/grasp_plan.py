"""What a URDF object's grasp planning costs when its world opens: the first development objects
of the shipped manifest (random_urdfs 000-...), drawn as the object bench draws them (seed 1),
opened in each engine and scenario; the world's open and, within it, the planner (each engine's
``plan_in_world``: the face map's ray tests and the choice of the section, for every closing
direction tried) timed, one core.

Usage: python benchmarks/grasp_plan.py [--count 20] [--engines pybullet,mujoco]
"""
import argparse
import importlib
import os
import time

import numpy as np

from tacframe import config
from tacframe.bench_engines import engine_configs
from tacframe.bench_objects import DRAW_KEYS, episode_draw, read_manifest
from tacframe.errors import TacframeError
from tacframe.method.params import PHASE_PARAMS, TASK_PARAMS
from tacframe.plugins import default_manager
from tacframe.rig import Rig

import machine

MANIFEST = os.path.join(os.path.dirname(__file__), "..", "examples", "bench",
                        "objects-pybullet-data.yaml")


def timed_planner(engine: str, spent: list):
    """Wrap the engine's plan_in_world so that each call's wall time is appended to ``spent``."""
    module = importlib.import_module(f"tacframe_{engine}.grasp")
    inner = module.plan_in_world

    def plan_in_world(*args):
        t0 = time.perf_counter()
        try:
            return inner(*args)
        finally:
            spent.append(time.perf_counter() - t0)
    module.plan_in_world = plan_in_world


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--count", type=int, default=20)
    ap.add_argument("--engines", default="pybullet,mujoco")
    args = ap.parse_args()
    machine.start()
    objects = read_manifest(MANIFEST)["random_urdfs_dev"]["objects"][:args.count]
    m = default_manager()
    for engine in args.engines.split(","):
        spent: list = []
        timed_planner(engine, spent)
        for scenario in ("air", "contact"):
            opens, plans, refused = [], [], 0
            for index, (_, full, draw) in enumerate(objects):
                sets = [f"{DRAW_KEYS[k]}={v!r}" for k, v in episode_draw(1, index, draw).items()]
                cfg = config.load(engine_configs(engine)[scenario], m.registry,
                                  [f"world.object={full}", *sets], task_params=TASK_PARAMS,
                                  phase_params=PHASE_PARAMS)
                rig = Rig(cfg, m.registry, seed=1)
                spent.clear()
                t0 = time.perf_counter()
                try:
                    rig.build()
                    rig.open()
                except TacframeError:
                    refused += 1
                opens.append(time.perf_counter() - t0)
                plans.append(sum(spent))
                with open(os.devnull, "w") as quiet:
                    rig.close(log=quiet)
            o, p = np.array(opens) * 1e3, np.array(plans) * 1e3
            print(f"{engine} {scenario}: {len(o)} objects ({refused} did not open: refused or "
                  f"not loaded), the world's open p50 {np.median(o):.0f} ms (total {o.sum() / 1e3:.1f} s), the planner p50 "
                  f"{np.median(p):.0f} ms (total {p.sum() / 1e3:.1f} s, {p.sum() / o.sum():.0%} "
                  f"of the opens)")


if __name__ == "__main__":
    main()
