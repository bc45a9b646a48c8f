"""The robustness sweep's draws (``tacframe bench sweep``, tacframe/bench.py): the ranges each
episode draws from, uniformly and in a fixed order, the ranges a file or ``--range`` sets, and
each episode's object, draw and the config overrides that apply it."""
from __future__ import annotations

from tacframe.bench_tables import OBJECTS

# Default ranges of the robustness sweep: uniform draws per episode. Override with
# `--ranges FILE` or `--range KEY=LO,HI` (KEY one of these names). Objects are drawn uniformly from OBJECTS.
# New keys go last: each episode draws them in this order, so earlier draws stay as they were.
SWEEP_RANGES = {
    "object_size_scale": (0.9, 1.1),       # ±10 % in every dimension
    "object_mass_scale": (0.7, 1.3),       # ±30 % mass
    "object_friction_scale": (0.8, 1.2),   # ±20 % friction
    "grasp_offset_fraction": (0.15, 0.30), # where along the object it is held, from the model's
                                           # centre of mass
    "target_deg": (20.0, 40.0),            # the in-hand rotation asked for
    "noise_mm": (0.0, 0.01),               # tactile noise per displacement component
    "disturbance_std_n": (0.0, 0.05),      # a random force on the object, per step
    "object_com_shift_fraction": (-0.05, 0.05),  # the true centre of mass off the model's, along
                                           # the length (an uneven fill, a hidden weight): the lever
                                           # the object really has is not the one grasped for
    "object_stiffness_scale": (0.7, 1.3),  # ±30 % contact stiffness (compliant objects)
    # The method's initial q, off by default (the config's values): n_task_initial tilted off
    # its default by an angle drawn from this range, toward an azimuth drawn uniformly, and each
    # component of n_coor_initial_deg (deg per cycle) drawn from its range. With them drawn the
    # value of the online adjustment (CG against NOA) is measured rather than assumed.
    "n_task_tilt_deg": (0.0, 0.0),
    "n_task_azimuth_deg": (0.0, 360.0),
    "n_coor_theta1_deg": (0.0, 0.0),
    "n_coor_theta2_deg": (0.0, 0.0),
    "n_coor_theta3_deg": (0.0, 0.0),
}


def tilted(axis, tilt_deg: float, azimuth_deg: float) -> list[float]:
    """A unit vector ``tilt_deg`` off ``axis``, toward ``azimuth_deg`` about it."""
    import numpy as np
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    u = np.cross(a, [1.0, 0.0, 0.0] if abs(a[0]) < 0.9 else [0.0, 1.0, 0.0])
    u /= np.linalg.norm(u)
    v = np.cross(a, u)
    t, z = np.radians(tilt_deg), np.radians(azimuth_deg)
    d = np.cos(t) * a + np.sin(t) * (np.cos(z) * u + np.sin(z) * v)
    return [float(x) for x in d]


def read_ranges(path: str, base: dict) -> dict:
    """The sweep's ranges from a YAML file, ``ranges: {KEY: [LO, HI], ...}``, over ``base``;
    keys it leaves out keep their ranges. examples/bench/sweep-ranges.yaml lists the defaults."""
    from tacframe.config import line_of, read_yaml
    from tacframe.errors import ConfigError
    from tacframe.params import did_you_mean
    data, text = read_yaml(path)

    def fail(message: str, key: str):
        return ConfigError(message, file=str(path), key=key, line=line_of(text, key))
    for top in data:
        if top != "ranges":
            raise fail(f"unknown key{did_you_mean(str(top), ['ranges'])}; the file holds "
                       f"`ranges: {{KEY: [LO, HI]}}`", str(top))
    section = data.get("ranges") or {}
    if not isinstance(section, dict):
        raise fail(f"expected a mapping KEY: [LO, HI], got {type(section).__name__}", "ranges")
    ranges = dict(base)
    for key, span in section.items():
        dotted = f"ranges.{key}"
        if (not isinstance(span, (list, tuple)) or len(span) != 2
                or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in span)):
            raise fail(f"expected [LO, HI], two numbers, got {span!r}", dotted)
        problem = _range_problem(str(key), float(span[0]), float(span[1]), base)
        if problem:
            raise fail(problem, dotted)
        ranges[key] = (float(span[0]), float(span[1]))
    return ranges


def _range_problem(key: str, lo: float, hi: float, known) -> str | None:
    """What is wrong with one range, for the file and for ``--range`` alike, or None."""
    from tacframe.params import did_you_mean
    if key not in known:
        return f"unknown range{did_you_mean(key, known)}; keys: {', '.join(known)}"
    if lo > hi:
        return f"LO {lo:g} is above HI {hi:g}"
    return None


def sweep_draw(i: int, seed: int, ranges: dict) -> tuple[str, dict]:
    """Episode i's object and drawn values, in the order of ``ranges``."""
    import numpy as np
    rng = np.random.default_rng([seed, i])
    obj = OBJECTS[int(rng.integers(len(OBJECTS)))]
    return obj, {k: float(rng.uniform(lo, hi)) for k, (lo, hi) in ranges.items()}


def sweep_overrides(i: int, seed: int, ranges: dict) -> tuple[str, dict, list[str]]:
    """Episode i's draw: the object, the drawn values, and the --set overrides they make."""
    obj, v = sweep_draw(i, seed, ranges)
    sets = [f"world.object_size_scale={v['object_size_scale']!r}",
            f"world.object_mass_scale={v['object_mass_scale']!r}",
            f"world.object_friction_scale={v['object_friction_scale']!r}",
            f"world.grasp_offset_fraction={v['grasp_offset_fraction']!r}",
            f"world.object_com_shift_fraction={v['object_com_shift_fraction']!r}",
            f"world.object_stiffness_scale={v['object_stiffness_scale']!r}",
            f"task.target_deg={v['target_deg']!r}",
            f"tactile.left.noise_mm={v['noise_mm']!r}", f"tactile.right.noise_mm={v['noise_mm']!r}"]
    if v["disturbance_std_n"] > 0:
        sets.append("world.disturbances=[{type: random, std_n: %r}]" % v["disturbance_std_n"])
    if ranges["n_task_tilt_deg"] != (0.0, 0.0):
        from tacframe.method.params import TASK_PARAMS
        from tacframe.params import default_of
        n = tilted(default_of(TASK_PARAMS, "n_task_initial"), v["n_task_tilt_deg"],
                   v["n_task_azimuth_deg"])
        sets.append(f"task.n_task_initial={n!r}")
    coor = [v[f"n_coor_theta{k}_deg"] for k in (1, 2, 3)]
    if any(ranges[f"n_coor_theta{k}_deg"] != (0.0, 0.0) for k in (1, 2, 3)):
        sets.append(f"task.n_coor_initial_deg={coor!r}")
    return obj, v, sets


def sweep_ranges(path: str | None, items) -> dict:
    """The sweep's ranges: the defaults, then a ``--ranges`` file's (``path``), then each
    ``--range KEY=LO,HI`` in ``items``; a malformed one is a UsageError naming it."""
    from tacframe.errors import UsageError
    ranges = dict(SWEEP_RANGES)
    if path:
        ranges = read_ranges(path, ranges)
    for item in items:
        key, _, span = item.partition("=")
        try:
            lo, hi = (float(x) for x in span.split(","))
        except ValueError:
            raise UsageError(f"--range {item!r}: expected KEY=LO,HI") from None
        problem = _range_problem(key, lo, hi, ranges)
        if problem:
            raise UsageError(f"--range {item!r}: {problem}")
        ranges[key] = (lo, hi)
    return ranges
