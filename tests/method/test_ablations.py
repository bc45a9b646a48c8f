"""Each ablation group switches off exactly its part (METHOD.md "Ablations"), and nothing else."""
import numpy as np
import pytest

from tacframe.errors import ConfigError
from tacframe.method.controller import Controller, Observation
from tacframe.method.optimiser import PROBE
from tacframe.method.params import TASK_PARAMS
from tacframe.params import validate_params
from tests.method.synth import R_LEFT, R_RIGHT, frame, obs_parts


def run(scenario, ablation, cycles=120, **kw):
    ph = validate_params(TASK_PARAMS, {"scenario": scenario, "target_deg": 20,
                                       "ablation": ablation, "n_coor_initial_deg": [0.5, 0, 0],
                                       **kw}, "task")
    ctrl = Controller(ph, 1 / 30, [R_LEFT, R_RIGHT], (0.5, 20.0), 3.0, 0.05)
    grip, arm = obs_parts()
    cmds = []
    for k in range(cycles):
        # Alternate slipping (|S1| = 0.3 mm > d_lim) and quiet (0.01 mm) stretches of 10 cycles.
        s = 0.3 if (k // 10) % 2 == 0 else 0.01
        frames = [frame(shear_mm=(s, 0.0), twist_rad=0.004, index=k),
                  frame(shear_mm=(s, 0.0), twist_rad=-0.004, index=k)]
        cmds.append(ctrl.step(Observation(k / 30, frames, grip, arm)))
    return ctrl, cmds


def parts(cmds, key):
    return [c.parts[key] for c in cmds]


def moved(vs):
    return any(np.linalg.norm(v) > 0 for v in vs)


def probes(cmds):
    return any(c.plan == PROBE for c in cmds)


def raised(cmds):
    return any(x > 0 for x in parts(cmds, "constraint_dn"))


def lowered(cmds):
    return any(x < 0 for x in parts(cmds, "task_dn"))


def test_contact_CG_has_every_part():
    ctrl, c = run("contact", "CG")
    assert moved(parts(c, "task_m")) and moved(parts(c, "coordinating_m")) and raised(c)
    assert probes(c) and ctrl.opt.updates > 0


def test_contact_NTO_has_no_task_translation_and_so_nothing_to_optimise():
    ctrl, c = run("contact", "NTO")
    assert not moved(parts(c, "task_m")) and not probes(c)
    assert moved(parts(c, "coordinating_m")) and raised(c)


def test_contact_NCB_never_raises_the_force():
    ctrl, c = run("contact", "NCB")
    assert not raised(c) and all(x.grip_force_n == c[0].grip_force_n for x in c)
    assert moved(parts(c, "task_m")) and moved(parts(c, "coordinating_m")) and probes(c)


def test_contact_NC_has_no_coordinating_motion():
    ctrl, c = run("contact", "NC")
    assert not moved(parts(c, "coordinating_m"))
    assert moved(parts(c, "task_m")) and raised(c) and probes(c)


def test_contact_NOA_keeps_n_task():
    ctrl, c = run("contact", "NOA")
    assert not probes(c) and ctrl.opt.updates == 0
    assert all(np.array_equal(q, [0, 0, -1]) for q in parts(c, "q"))
    assert moved(parts(c, "task_m")) and moved(parts(c, "coordinating_m")) and raised(c)


def test_air_CG_has_every_part():
    ctrl, c = run("air", "CG")
    assert lowered(c) and raised(c) and moved(parts(c, "rotation_rpy_rad")) and probes(c)
    assert not moved(parts(c, "task_m")) and not moved(parts(c, "coordinating_m"))


def test_air_NTO_never_lowers_the_force():
    ctrl, c = run("air", "NTO")
    assert not lowered(c) and raised(c) and moved(parts(c, "rotation_rpy_rad")) and probes(c)


def test_air_NCB_never_raises_the_force():
    ctrl, c = run("air", "NCB")
    assert not raised(c) and lowered(c) and moved(parts(c, "rotation_rpy_rad")) and probes(c)


def test_air_NC_never_rotates_and_so_has_nothing_to_optimise():
    ctrl, c = run("air", "NC")
    assert not moved(parts(c, "rotation_rpy_rad")) and not probes(c)
    assert lowered(c) and raised(c)


def test_air_NOA_rotates_by_the_initial_n_coor():
    """The paper's n_coor (``n_coor_about_pivot_axis: false``): the three world angles as given."""
    ctrl, c = run("air", "NOA", n_coor_about_pivot_axis=False)
    assert not probes(c) and ctrl.opt.updates == 0
    assert all(np.allclose(np.degrees(r), [0.5, 0, 0]) for r in parts(c, "rotation_rpy_rad"))
    assert lowered(c) and raised(c)


def test_air_NOA_about_the_pivot_axis_keeps_the_initial_n_coor_part_about_it():
    """tacframe's default: the hand turns about the pivot axis (the hand's y, the world's y
    here) only, at the rate of n_coor_initial_deg's part about it; the parts about the world's z
    and x (θ1, θ3) are dropped, and NOA keeps that rate (against the target's sense: one in it
    starts at zero, ``n_coor_never_with_turn``)."""
    ctrl, c = run("air", "NOA", n_coor_initial_deg=[0.4, -0.3, -0.2])
    assert not probes(c) and ctrl.opt.updates == 0
    rpy = np.degrees(parts(c, "rotation_rpy_rad"))
    assert np.allclose(rpy[:, [0, 2]], 0.0, atol=1e-12)
    assert np.allclose(rpy[:, 1], -0.3, atol=2e-3)      # the rotation vector's y, to first order
    ctrl, c = run("air", "NOA", n_coor_initial_deg=[0.4, 0.3, -0.2])
    assert not moved(parts(c, "rotation_rpy_rad"))
    ctrl, c = run("air", "NOA", n_coor_initial_deg=[0.5, 0.0, 0.0])
    assert not moved(parts(c, "rotation_rpy_rad"))


def test_speed_headroom_is_checked():
    with pytest.raises(ConfigError, match="task.speed_mm_s|headroom"):
        run("contact", "CG", cycles=1, speed_mm_s=40.0)


def test_the_air_task_step_is_dF_or_a_fraction_of_the_grip():
    """Eq. (A1) steps by ΔF (air_force_step_fraction = 0); tacframe's default, a deviation,
    by a fraction of the grip, so the step shrinks with it."""
    _, paper = run("air", "CG", cycles=30, air_force_step_fraction=0.0)
    assert {round(x, 9) for x in parts(paper, "task_dn") if x} == {-0.05}
    _, rel = run("air", "CG", cycles=30, air_force_step_fraction=0.01)
    steps = [(x, c.grip_force_n) for x, c in zip(parts(rel, "task_dn"), rel) if x]
    # task_dn = -0.01 F_(n-1), and the command is F_(n-1) + task_dn
    assert steps and all(x == pytest.approx(-0.01 * (f - x), rel=1e-9) for x, f in steps)


@pytest.mark.parametrize("scenario", ["air", "contact"])
def test_the_slip_threshold_is_fixed_or_a_fraction_of_the_indentation(scenario):
    """The paper's fixed d_lim (0.15 mm) against d_lim = u |S1·n|: with a 1.0 mm indentation and
    u = 0.5 the 0.3 mm shear of run()'s slipping stretches is under the threshold, so the
    constraint-based action never raises the grip; with the fixed d_lim it does."""
    _, paper = run(scenario, "CG", cycles=30)
    assert any(x > 0 for x in parts(paper, "constraint_dn"))
    ph = validate_params(TASK_PARAMS, {"scenario": scenario, "target_deg": 20,
                                       "slip_threshold_ratio": 0.5}, "task")
    ctrl = Controller(ph, 1 / 30, [R_LEFT, R_RIGHT], (0.5, 20.0), 3.0, 0.05)
    grip, arm = obs_parts()
    for indent, raised in ((1.0, False), (0.4, True)):      # d_lim = 0.5 mm, then 0.2 mm
        frames = [frame(shear_mm=(0.3, 0.0), indent_mm=indent, index=k) for k in (1, 2)]
        feats = ctrl.features(frames)
        assert ctrl.slip_threshold_mm(feats) == pytest.approx(0.5 * indent)
        cmd = ctrl.step(Observation(0.0, frames, grip, arm))
        assert (cmd.parts["constraint_dn"] > 0) is raised


def test_the_rotation_brake_holds_and_raises_the_grip_while_s2_is_high():
    """air_rotation_brake_ratio: with S2 above the ratio times λ0 the task-oriented action does
    not lower the grip and the grip rises by the air task's step; below it, the paper's Eq. (A1)
    lowers it; off (null), the paper's behaviour whatever S2."""
    grip, arm = obs_parts()
    frames = [frame(twist_rad=0.008, index=1, sensor="l"), frame(twist_rad=-0.008, index=1)]

    def step(ratio):
        ph = validate_params(TASK_PARAMS, {"scenario": "air", "target_deg": 20,
                                           "air_rotation_brake_ratio": ratio}, "task")
        ctrl = Controller(ph, 1 / 30, [R_LEFT, R_RIGHT], (0.5, 20.0), 3.0, 0.05)
        s2 = ctrl.features(frames).s2_mm
        return ctrl.step(Observation(0.0, frames, grip, arm)), s2 / ph["lambda0_mm"]
    cmd, s2_over_lambda = step(None)
    assert s2_over_lambda > 1.0 and cmd.parts["task_dn"] < 0 and cmd.parts["constraint_dn"] == 0
    braked, _ = step(0.5 * s2_over_lambda)
    assert braked.parts["task_dn"] == 0 and braked.parts["constraint_dn"] == pytest.approx(0.1)
    free, _ = step(2.0 * s2_over_lambda)
    assert free.parts["task_dn"] < 0 and free.parts["constraint_dn"] == 0


@pytest.mark.parametrize("given, expected", [(None, 10.0), (15.0, 15.0), (30.0, 20.0)])
def test_a_phase_starts_from_the_grip_it_is_given_within_the_safe_range(given, expected):
    """The host gives the first phase the grip its grasp settled at (host.settle_*); without
    one, the phase's own ``grip_force_n``; either way within the safe range."""
    ph = validate_params(TASK_PARAMS, {"scenario": "air", "target_deg": 20}, "task")
    ctrl = Controller(ph, 1 / 30, [R_LEFT, R_RIGHT], (0.5, 20.0), 3.0, 0.05, grip_force_n=given)
    assert ctrl.force_n == expected
