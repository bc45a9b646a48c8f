"""Loss, finite-difference optimiser convergence, and exact probe-and-return."""
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from tacframe.geometry import rotvec_from_matrix, rpy_world
from tacframe.method.controller import Controller, Observation
from tacframe.method.loss import loss, rotation_loss, slip_loss
from tacframe.method.optimiser import NOMINAL, PROBE, RETURN, FiniteDifferenceOptimiser
from tacframe.method.params import TASK_PARAMS
from tacframe.params import validate_params
from tests.method.synth import R_LEFT, R_RIGHT, frame, obs_parts


def phase(**kw):
    return validate_params(TASK_PARAMS, {"scenario": "contact", "target_deg": 20, **kw}, "task")


def test_loss_terms():
    assert slip_loss(0.3) == pytest.approx(0.09)
    lam = 0.05
    assert rotation_loss(lam, lam) == pytest.approx(-lam ** 2)          # the minimum
    assert rotation_loss(0.02, lam) > rotation_loss(lam, lam) < rotation_loss(0.08, lam)
    assert rotation_loss(-0.02, lam) == pytest.approx(0.0004)          # the wrong way costs
    assert rotation_loss(0.0, lam) == 0.0
    assert loss(0.1, 0.05, 0.05) == pytest.approx(0.01 - 0.0025)


def drive(opt, f, rng, noise, cycles):
    """Run the schedule against a landscape: each tick sees the loss of the previous plan."""
    L, updates = f(opt.q), []
    for _ in range(cycles):
        plan = opt.tick(L)
        if plan.kind == RETURN:
            opt.returned()
        L = f(plan.q) + rng.normal(0.0, noise)
        if opt.last_update is not None:
            updates.append(opt.q.copy())
    return updates


def test_converges_on_a_noisy_quadratic():
    target = np.array([0.02, -0.03, 0.01])
    f = lambda q: float(np.sum((q - target) ** 2)) * 100.0
    opt = FiniteDifferenceOptimiser(np.zeros(3), 0.005, 0.0025, 5, 2,
                                    lambda q: np.clip(q, -0.05, 0.05))
    updates = drive(opt, f, np.random.default_rng(1), 0.001, 2000)
    errors = [np.linalg.norm(q - target) for q in updates]
    assert errors[0] < np.linalg.norm(target)
    first_close = next(i for i, e in enumerate(errors) if e < 0.1 * np.linalg.norm(target))
    assert first_close <= 6          # within 7 gradient estimates
    assert max(errors[first_close:]) < 0.2 * np.linalg.norm(target)   # and it stays there


def test_converges_on_the_sphere_for_n_task():
    target = np.array([0.6, 0.0, -0.8])
    f = lambda q: float(np.sum((q / np.linalg.norm(q) - target) ** 2))
    from tacframe.method.loss import renormalise
    q0 = np.array([0.0, 0.0, -1.0])
    opt = FiniteDifferenceOptimiser(q0, 0.2, 0.8, 5, 2, lambda q: renormalise(q, q0))
    updates = drive(opt, f, np.random.default_rng(2), 0.01, 3000)
    angle = [math.degrees(math.acos(min(1.0, float(q @ target)))) for q in updates]
    assert angle[0] < 36.87
    assert next(i for i, a in enumerate(angle) if a < 5.0) <= 10
    assert all(abs(np.linalg.norm(q) - 1.0) < 1e-12 for q in updates)


def test_one_gradient_is_six_probes_in_order():
    opt = FiniteDifferenceOptimiser(np.zeros(3), 0.1, 1.0, 3, 2, lambda q: q)
    kinds = []
    for _ in range(40):
        p = opt.tick(0.0)
        if p.kind == RETURN:
            opt.returned()
        kinds.append((p.kind, p.component, p.sign))
        if opt.last_update is not None:
            break
    probes = [k for k in kinds if k[0] == PROBE]
    assert [(c, s) for _, c, s in probes] == [(0, 1), (0, 1), (0, -1), (0, -1), (1, 1), (1, 1),
                                               (1, -1), (1, -1), (2, 1), (2, 1), (2, -1), (2, -1)]
    assert sum(k[0] == RETURN for k in kinds) == 6


def _run_controller(ph, cycles, seed, R_GH=np.eye(3), table_offset_m=None):
    ctrl = Controller(ph, 1 / 30, [R_LEFT, R_RIGHT], (0.5, 20.0), 3.0, 0.05,
                      table_offset_m=table_offset_m)
    rng = np.random.default_rng(seed)
    grip, arm = obs_parts()
    from tacframe import ArmPose
    arm = ArmPose(arm.position_m, R_GH, 0.0)
    out = []
    for k in range(cycles):
        sh = rng.normal(0, 0.15, 2)
        tw = rng.normal(0, 0.01)
        frames = [frame(shear_mm=sh, twist_rad=tw, patch_radius_mm=7, index=k),
                  frame(shear_mm=-sh, twist_rad=-tw, patch_radius_mm=7, index=k)]
        out.append(ctrl.step(Observation(k / 30, frames, grip, arm)))
    return ctrl, out


def test_probe_and_return_keeps_the_nominal_translation_exactly():
    ctrl, cmds = _run_controller(phase(ablation="NC"), 400, 3)
    v0dt = ctrl.v0_m_s / 30
    commanded, nominal = np.zeros(3), np.zeros(3)
    checked = 0
    for c in cmds:
        commanded += c.parts["task_m"]
        nominal += v0dt * c.parts["q"]
        if c.plan == NOMINAL:
            assert np.linalg.norm(commanded - nominal) < 1e-9
            checked += 1
    assert ctrl.opt.updates >= 3 and checked > 100
    assert any(c.plan == PROBE for c in cmds)


def test_probe_and_return_keeps_the_nominal_posture_exactly():
    ph = phase(scenario="air", n_coor_initial_deg=[1.0, -0.5, 2.0], learning_rate_coor=5.0)
    ctrl, cmds = _run_controller(ph, 400, 4)
    C, N = np.eye(3), np.eye(3)
    checked = 0
    for c in cmds:
        C = rpy_world(c.rotate_rpy_rad) @ C
        N = rpy_world(c.parts["q"]) @ N
        assert np.all(np.abs(np.degrees(c.rotate_rpy_rad)) <= 3.0 + 1e-9)
        if c.plan == NOMINAL:
            assert np.linalg.norm(rotvec_from_matrix(C @ N.T)) < 1e-9
            checked += 1
    assert ctrl.opt.updates >= 3 and checked > 100


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), scenario=st.sampled_from(["contact", "air"]),
       ablation=st.sampled_from(["CG", "NTO", "NCB", "NC", "NOA"]),
       force=st.floats(0.0, 40.0), step=st.floats(0.0, 3.0))
def test_force_and_rotation_clamps_always_hold(seed, scenario, ablation, force, step):
    ph = phase(scenario=scenario, ablation=ablation, grip_force_n=force, force_step_n=step,
               n_coor_initial_deg=[5.0, -7.0, 3.0], learning_rate_coor=500.0)
    ctrl, cmds = _run_controller(ph, 60, seed)
    for c in cmds:
        assert 0.5 <= c.grip_force_n <= 20.0
        assert np.all(np.abs(c.rotate_rpy_rad) <= math.radians(3.0) + 1e-12)
        assert np.linalg.norm(c.translate_m) <= 3 * ctrl.v0_m_s / 30 + 1e-12


def test_a_step_never_leaves_the_trust_region():
    """Eq. (10)'s step, shortened to max_step: a central difference over ±ε says nothing about L
    beyond about ε, so a steep gradient must not throw n_task across the sphere in one update."""
    from tacframe.method.loss import gradient_step
    q = np.array([0.0, 0.0, -1.0])
    steep = np.array([0.0, 0.0, -40.0])              # α ∇L = 800: would flip n_task
    out = gradient_step(q, steep, 20.0, max_step=0.3)
    assert np.isclose(np.linalg.norm(out - q), 0.3)
    assert np.allclose((out - q) / 0.3, [0, 0, 1])  # along -∇L, only shorter
    small = np.array([0.001, 0.0, 0.0])
    assert np.allclose(gradient_step(q, small, 20.0, max_step=0.3), q - 20.0 * small)
    assert np.allclose(gradient_step(q, steep, 20.0), q - 20.0 * steep)   # no limit by default


def test_off_axis_removes_only_the_pivot_component():
    from tacframe.method.loss import off_axis
    a = np.array([0.0, 1.0, 0.0])
    q = np.array([0.3, -0.6, -0.7])
    assert np.allclose(off_axis(q, a), [0.3, 0.0, -0.7])
    assert off_axis(q, None) is q


@pytest.mark.parametrize("in_plane", [True, False])
def test_n_task_stays_in_the_pivot_plane_when_asked(in_plane):
    """With the hand turned (R_GH ≠ I), the pivot axis in the world is R_GH a_H: every update
    leaves n_task perpendicular to it; with the option off (the paper), the updates move n_task
    out of that plane under the same random shear."""
    from tacframe.geometry import matrix_from_rotvec
    R_GH = matrix_from_rotvec(np.array([0.3, -0.2, 0.5]))
    ctrl, cmds = _run_controller(phase(n_task_in_pivot_plane=in_plane), 400, 5, R_GH=R_GH)
    a_G = R_GH @ np.array([0.0, 1.0, 0.0])
    q0 = np.array([0.0, 0.0, -1.0])                   # n_task_initial; updated from then on
    along = [abs(float(c.parts["q"] @ a_G)) for c in cmds
             if c.plan == NOMINAL and not np.allclose(c.parts["q"], q0)]
    assert ctrl.opt.updates >= 3 and along
    if in_plane:
        assert max(along) < 1e-12 and np.isclose(np.linalg.norm(ctrl.opt.q), 1.0)
    else:
        assert max(along) > 0.05


def test_the_push_across_the_lever_is_perpendicular_to_it_and_down():
    from tacframe.method.loss import push_across_lever, toward
    a = np.array([0.0, 1.0, 0.0])
    for x in (0.04, -0.04):
        push, l = push_across_lever(np.array([x, 0.02, -0.03]), a)
        assert abs(push @ l) < 1e-12 and abs(push @ a) < 1e-12 and push[2] < 0
        assert np.allclose(l, np.array([x, 0.0, -0.03]) / math.hypot(x, 0.03))
        assert push[0] * x < 0                        # horizontally away from the table point
    down, none = push_across_lever(np.array([0.0, 0.05, 0.0]), a)    # along the axis: no lever
    assert np.allclose(down, [0, 0, -1]) and not none.any()
    l = np.array([0.6, 0.0, -0.8])
    assert np.allclose(toward(np.array([-0.6, 0.0, 0.8]), l), 0.0)   # straight away: nothing left
    assert np.allclose(toward(np.array([0.8, 0.0, 0.6]), l), [0.8, 0.0, 0.6])  # across: kept
    q = toward(np.array([-1.0, 0.0, 0.5]), l)                        # partly away: its part across
    assert abs(q @ l) < 1e-12 and np.allclose(q, [-0.4, 0.0, -0.3])


@pytest.mark.parametrize("from_plan", [True, False])
def test_the_push_starts_across_the_planned_lever_and_never_pulls_away(from_plan):
    """With a planned table contact (PlansGrasp) the first push is across the lever, and neither
    an update of n_task nor the coordinating action moves the grasp away from the table point,
    under a random shear that moves both about; with the option off (the paper), n_task starts
    at n_task_initial and both can."""
    from tacframe.geometry import matrix_from_rotvec
    R_GH = matrix_from_rotvec(np.array([0.0, 0.0, 0.4]))            # the hand turned about z
    offset = R_GH @ np.array([0.05, 0.01, 0.0]) + np.array([0.0, 0.0, -0.02])
    ctrl, cmds = _run_controller(phase(table_lever_from_plan=from_plan), 800, 5, R_GH=R_GH,
                                 table_offset_m=offset)
    a_G = R_GH @ np.array([0.0, 1.0, 0.0])
    l = offset - (offset @ a_G) * a_G
    l /= np.linalg.norm(l)
    first = cmds[0].parts["q"]
    against = [float(c.parts["q"] @ l) for c in cmds if c.plan == NOMINAL]
    v2_against = [float(c.parts["coordinating_m"] @ l) / (ctrl.v0_m_s / 30) for c in cmds]
    assert ctrl.opt.updates >= 3 and sum(c.parts["coordinating_m"].any() for c in cmds) > 50
    if from_plan:
        assert abs(first @ l) < 1e-12 and abs(first @ a_G) < 1e-12 and first[2] < 0
        assert min(against) > -1e-12 and min(v2_against) > -1e-12
    else:
        assert np.allclose(first, [0.0, 0.0, -1.0]) and min(against) < -0.05
        assert min(v2_against) < -0.3


@pytest.mark.parametrize("about_pivot", [True, False])
def test_n_coor_turns_the_hand_about_the_pivot_axis_only_when_asked(about_pivot):
    """With the hand turned (R_GH ≠ I), the pivot axis in the world is R_GH a_H: every rotation
    the air's coordinating action commands, probes and returns included, is about it, and a
    gradient costs two probes; with the option off (the paper), n_coor's three world angles turn
    the hand about other axes too, and a gradient costs six."""
    from tacframe.geometry import matrix_from_rotvec
    R_GH = matrix_from_rotvec(np.array([0.3, -0.2, 0.5]))
    ph = phase(scenario="air", n_coor_initial_deg=[1.0, -0.5, 2.0],
               n_coor_about_pivot_axis=about_pivot)
    ctrl, cmds = _run_controller(ph, 400, 6, R_GH=R_GH)
    a_G = R_GH @ np.array([0.0, 1.0, 0.0])
    w = [rotvec_from_matrix(rpy_world(c.rotate_rpy_rad)) for c in cmds if c.rotate_rpy_rad.any()]
    off = max(np.linalg.norm(np.cross(v, a_G)) for v in w)
    assert ctrl.opt.updates >= 3
    first_update = next(i for i, c in enumerate(cmds) if c.plan != NOMINAL)
    probes = {c.parts["probe"] for c in cmds[first_update:first_update + 40] if c.plan == PROBE}
    if about_pivot:
        assert off < 1e-12 and probes == {(0, 1), (0, -1)}
    else:
        assert off > 1e-3 and len(probes) == 6


@pytest.mark.parametrize("target_deg", [20.0, -20.0])
@pytest.mark.parametrize("never_with", [True, False])
def test_the_hand_never_turns_with_the_target_when_asked(never_with, target_deg):
    """In the air, about the pivot axis: the rate s of the coordinating rotation never turns the
    hand in the target's sense with ``n_coor_never_with_turn`` (a start in that sense begins at
    zero, and no update crosses it); with the option off the start and the updates go either
    way. The probes perturb s both ways regardless."""
    sense = 1.0 if target_deg > 0 else -1.0
    ph = phase(scenario="air", target_deg=target_deg, n_coor_initial_deg=[0.0, sense * 1.0, 0.0],
               n_coor_never_with_turn=never_with)
    ctrl = Controller(ph, 1 / 30, [R_LEFT, R_RIGHT], (0.5, 20.0), 3.0, 0.05)
    rng = np.random.default_rng(4)
    grip, arm = obs_parts()
    rates, probes = [], set()
    for k in range(400):
        sh, tw = rng.normal(0, 0.15, 2), rng.normal(0, 0.01)
        frames = [frame(shear_mm=sh, twist_rad=tw, patch_radius_mm=7, index=k),
                  frame(shear_mm=-sh, twist_rad=-tw, patch_radius_mm=7, index=k)]
        c = ctrl.step(Observation(k / 30, frames, grip, arm))
        rates.append(sense * float(ctrl.opt.q[0]))
        if c.plan == PROBE:
            probes.add(c.parts["probe"])
    assert ctrl.opt.updates >= 3 and probes == {(0, 1), (0, -1)}
    if never_with:
        assert rates[0] == 0.0 and max(rates) <= 0.0 and min(rates) < 0.0
    else:
        assert rates[0] == pytest.approx(math.radians(1.0))
