"""Opening simulated rigs and hosts from example configs, for the engine tests."""
from tacframe import config
from tacframe.host import Host
from tacframe.method.params import PHASE_PARAMS, TASK_PARAMS
from tacframe.rig import Rig


def open_rig(manager, path, overrides=(), roles=None) -> Rig:
    """A rig from the config at ``path`` with overrides, built, its world open and ``roles``
    (None: every driver)."""
    cfg = config.load(path, manager.registry, list(overrides), task_params=TASK_PARAMS,
                      phase_params=PHASE_PARAMS)
    r = Rig(cfg, manager.registry)
    r.build()
    if roles is None:
        r.open()
    else:
        r.world.open()
        for role in roles:
            r.drivers[role].open()
    return r


def rig_factory(manager, path_of, roles=None):
    """A generator for a fixture: yields make(scenario, *overrides), which opens a rig from
    ``path_of(scenario)`` with the overrides (:func:`open_rig`); every rig it opened is closed
    afterwards."""
    opened = []

    def make(scenario="air", *overrides):
        r = open_rig(manager, path_of(scenario), overrides, roles)
        opened.append(r)
        return r
    yield make
    for r in opened:
        if roles is None:
            r.close()
        else:
            r.world.close()


def host_of(manager, example: str, *sets: str, observers=(), seed: int = 0) -> Host:
    """A Host on an example config with overrides, in this process (its events and world at
    hand)."""
    cfg = config.load(example, manager.registry, list(sets), task_params=TASK_PARAMS,
                      phase_params=PHASE_PARAMS)
    return Host(cfg, manager, seed=seed, quiet=True, observers=list(observers))
