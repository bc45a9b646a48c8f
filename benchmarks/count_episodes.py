"""Whole episodes for an instruction count: run under callgrind, which counts the instructions
executed rather than the seconds, so two versions of the code compare to a fraction of a
percent on a machine whose speed drifts by tens of percent between minutes.

Usage: valgrind --tool=callgrind --callgrind-out-file=/dev/null \
           python benchmarks/count_episodes.py [ENGINE:SCENARIO:OBJECT ...]
(default: mujoco:air:glue_bottle mujoco:contact:stapler pybullet:contact:glue_bottle).
callgrind prints the total ("Collected"); each episode's outcome, cycles and final error are
printed so that two versions can be checked to run the same episodes. The total includes the
imports, the same for both versions.
"""
import sys

from tacframe import config
from tacframe.bench_engines import engine_configs
from tacframe.host import Host
from tacframe.method.params import PHASE_PARAMS, TASK_PARAMS
from tacframe.plugins import default_manager

DEFAULT = ("mujoco:air:glue_bottle", "mujoco:contact:stapler", "pybullet:contact:glue_bottle")


def main(specs) -> None:
    m = default_manager()
    for spec in specs:
        engine, scenario, obj = spec.split(":")
        cfg = config.load(engine_configs(engine)[scenario], m.registry,
                          [f"world.object={obj}", "task.budget_s=20"],
                          task_params=TASK_PARAMS, phase_params=PHASE_PARAMS)
        r = Host(cfg, m, quiet=True).run()
        print(f"{spec}: {r['outcome']}, {r['cycles']} cycles, final error "
              f"{r['final_error_deg']!r}°")


if __name__ == "__main__":
    main(sys.argv[1:] or DEFAULT)
