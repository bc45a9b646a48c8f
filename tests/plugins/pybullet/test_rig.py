"""The PyBullet drivers on real physics: force tracking, arm motion, tactile signs, determinism,
and whole episodes through the same interfaces as hardware (the scene: test_objects.py)."""
import json
import math
import subprocess
import sys

import numpy as np
import pybullet as pb
import pytest

from tacframe.geometry import rotvec_from_matrix
from tacframe.method.features import hand_features, sensor_features
from tacframe.sim.disturbances import Disturbance
from tacframe_pybullet.world import R_HC

OBJECTS = ["board_eraser", "glue_bottle", "glue_stick", "mouse", "stapler"]


@pytest.mark.parametrize("force_n", [3.0, 6.0, 12.0])
def test_the_gripper_applies_the_commanded_force(rig, force_n):
    r = rig("air", "world.object=board_eraser")
    g, w = r.get("gripper"), r.world
    g.set_force(force_n)
    w.advance(0.3)
    measured = np.mean([g.state().force_n for _ in range(1) if w.advance(1 / 30) is None])
    assert measured == pytest.approx(force_n, rel=0.03)
    assert 20.0 < g.state().opening_mm < 31.0          # across the 30 mm eraser, pads pressed in


def test_the_gripper_opens_wide_enough():
    from tacframe_pybullet.plugin import WORLD_PARAMS
    from tacframe.params import default_of
    assert default_of(WORLD_PARAMS, "max_opening_mm") >= 100.0


def test_the_pads_carry_their_friction_spin_and_travel(rig):
    """PyBullet 3.2.7 drops a whole changeDynamics call on a link given linear/angularDamping;
    the pads once ran at the default μ = 0.5, without spinning friction or travel limits."""
    from tacframe_pybullet.world import LEFT, PAD_FRICTION, PAD_SPIN_M, RIGHT
    r = rig("air", "world.object=board_eraser")
    w = r.world
    for side in (LEFT, RIGHT):
        info = pb.getDynamicsInfo(w.hand, side, physicsClientId=w.client)
        assert info[1] == PAD_FRICTION and info[7] == PAD_SPIN_M
    assert pb.getDynamicsInfo(w.obj.body, -1, physicsClientId=w.client)[7] == 0.0  # the gel's
    r.get("gripper").release()                  # an opening force on both pads: to the travel end
    w.advance(1.0)
    half_open = w.p["max_opening_mm"] / 2000.0
    for side in (LEFT, RIGHT):
        assert pb.getJointState(w.hand, side, physicsClientId=w.client)[0] <= half_open + 1e-3


def test_a_held_box_slides_at_the_coulomb_load(rig):
    """Pushed along the pads through its centre of mass, the eraser (μ 0.9 × pad 1.0) held at
    4 N starts to slide at 2 μ F = 7.2 N, within 10 %, and not before."""
    assert _slide_onset_n(rig, "board_eraser", 4.0) == pytest.approx(2 * 0.9 * 4.0, rel=0.1)


def _slide_onset_n(rig, obj, grip_n, ramp_to_n=12.0, ramp_s=2.0):
    """Gravity off, grasped at the centre of mass: the push along the pads, ramped, at which the
    object has moved 1 mm relative to the hand (None if it never does)."""
    r = rig("air", f"world.object={obj}", "world.grasp_offset_fraction=0")
    w, g = r.world, r.get("gripper")
    pb.setGravity(0, 0, 0, physicsClientId=w.client)
    g.set_force(grip_n)
    w.advance(0.5)
    ph, Rh = w.hand_pose()
    rel0 = Rh.T @ (w.object_pose()[0] - ph)
    for k in range(int(ramp_s / w.dt)):
        push = ramp_to_n * k * w.dt / ramp_s
        pb.applyExternalForce(w.obj.body, -1, (push * Rh[:, 0]).tolist(),
                              w.object_pose()[0].tolist(), pb.WORLD_FRAME, physicsClientId=w.client)
        w.advance(w.dt)
        ph, Rh = w.hand_pose()
        if np.linalg.norm(Rh.T @ (w.object_pose()[0] - ph) - rel0) > 1e-3:
            return push
    return None


@pytest.mark.parametrize("obj", ["glue_bottle", "glue_stick", "mouse", "stapler"])
def test_the_pads_close_onto_a_rigid_object_without_sinking_into_it(rig, obj):
    """The pads approach at a closing speed (world.closing_speed_mm_s) rather than under the bare
    grasp force: driven by the force alone they hit at about 1 m/s and sank 1.7 mm into the
    stapler's base plate, where they stayed, with 12 and 14 N on the pads for 10 N."""
    from tacframe_pybullet.drivers import pad_contacts
    r = rig("air", f"world.object={obj}")
    w = r.world
    w.advance(0.5)
    for side in (0, 1):
        cps = pad_contacts(w, side)
        assert cps, f"pad {side} lost the {obj}"
        assert min(cp[8] for cp in cps) > -2e-4                  # penetration under 0.2 mm
        assert sum(cp[9] for cp in cps) == pytest.approx(10.0, rel=0.05)


def test_the_stapler_is_held_at_its_coulomb_load(rig):
    """Its flanks are flush, so both parts meet the pads: pushed through its centre of mass at
    4 N of grip it slides at 2 μ F = 5.6 N (within 10 %), not at the half of it that a 5 mm
    strip of base plate held."""
    assert _slide_onset_n(rig, "stapler", 4.0) == pytest.approx(2 * 0.7 * 4.0, rel=0.1)


@pytest.mark.parametrize("obj, end, lever_min_m, lever_max_m", [
    ("board_eraser", "long", 0.045, 0.07), ("board_eraser", "short", 0.0, 0.012),
    ("glue_bottle", "long", 0.04, 0.07), ("glue_bottle", "short", 0.0, 0.015)])
def test_the_contact_layout_rests_the_chosen_end_on_the_table(rig, obj, end, lever_min_m,
                                                              lever_max_m):
    """contact_end: long puts the table contact about half the object's length from the grasp
    (horizontally); short puts it almost under the grasp."""
    r = rig("contact", f"world.object={obj}", f"world.contact_end={end}")
    w = r.world
    near = pb.getClosestPoints(w.obj.body, w.plane, 0.01, physicsClientId=w.client)
    assert near, "the object's low end is at the table"
    contact = np.mean([cp[5] for cp in near], axis=0)
    lever = abs(contact[0] - w.hand_pose()[0][0])
    assert lever_min_m < lever < lever_max_m


def test_the_fingers_are_coupled_so_a_side_load_does_not_shove_the_object(rig):
    r = rig("air", "world.object=glue_stick")
    w, c = r.world, r.world.client
    pb.setGravity(0, 0, 0, physicsClientId=c)
    _, Rh = w.hand_pose()
    for _ in range(int(1.0 / w.dt)):
        pb.applyExternalForce(w.obj.body, -1, (2.0 * Rh[:, 1]).tolist(),
                              w.object_pose()[0].tolist(), pb.WORLD_FRAME, physicsClientId=c)
        w.advance(w.dt)
    q = [pb.getJointState(w.hand, j, physicsClientId=c)[0] for j in (0, 1)]
    assert abs(q[0] - q[1]) < 2e-4                     # symmetric, as a linkage keeps them
    assert r.get("gripper").state().force_n == pytest.approx(10.0, rel=0.03)


def test_d_lim_sits_between_own_load_shear_and_gross_slip_shear(rig):
    """The reason for the default d_lim (tacframe.method.params): a held mouse's own weight at a
    6 N grip shears the gels less than d_lim, and a box face sliding through a 10 N grip shears
    them more. If the tactile model or the physics moves either, this says so."""
    from tacframe.method.params import TASK_PARAMS
    from tacframe.params import default_of
    d_lim = default_of(TASK_PARAMS, "slip_threshold_mm")

    def hand_slip(r):
        feats = [sensor_features(s.read()) for _, s in r.tactile()]
        return hand_features(feats, [R_HC[s.side] for _, s in r.tactile()],
                             np.array([0, 1.0, 0]), 1.0).slip_mm

    quiet = ("tactile.left.noise_mm=0", "tactile.right.noise_mm=0")
    mouse = rig("air", "world.object=mouse", *quiet)
    mouse.get("gripper").set_force(6.0)
    mouse.world.advance(1.0)
    assert 0.05 < hand_slip(mouse) < d_lim            # measured 0.066 mm (0.110 uncoupled)
    eraser = rig("air", "world.object=board_eraser", "world.grasp_offset_fraction=0", *quiet)
    w = eraser.world
    pb.setGravity(0, 0, 0, physicsClientId=w.client)
    pos, _ = w.object_pose()                         # the eraser pinned where it is; the hand
    pb.createConstraint(w.obj.body, -1, -1, -1, pb.JOINT_POINT2POINT, [0, 0, 0], [0, 0, 0],
                        pos.tolist(), physicsClientId=w.client)   # drags the pads over it
    eraser.get("arm").translate(np.array([0.004, 0.0, 0.0]), 0.005)
    w.advance(0.6)
    assert hand_slip(eraser) > d_lim                  # measured 0.214 mm


def test_floating_arm_translates_and_rotates_accurately(rig):
    r = rig("air", "world.object=board_eraser")
    arm, w = r.get("arm"), r.world
    p0 = arm.pose()
    arm.translate(np.array([0.005, 0.0, 0.0]), 0.02)
    w.advance(0.5)
    p1 = arm.pose()
    assert np.linalg.norm(p1.position_m - p0.position_m - [0.005, 0, 0]) < 3e-4
    for axis in range(3):
        before = arm.pose().rotation
        rpy = np.zeros(3)
        rpy[2 - axis] = math.radians(3.0)       # [θ1 about Z, θ2 about Y, θ3 about X]
        arm.rotate(rpy)
        w.advance(0.3)
        turned = rotvec_from_matrix(arm.pose().rotation @ before.T)
        expect = np.zeros(3)
        expect[axis] = math.radians(3.0)
        assert np.degrees(np.abs(turned - expect)).max() < 0.3
    arm.translate(np.array([0.0, 0.0, 0.05]), 0.01)
    w.advance(0.2)
    arm.stop()
    held = arm.pose().position_m
    w.advance(0.5)
    assert np.linalg.norm(arm.pose().position_m - held) < 5e-4


def test_pushing_a_held_object_shears_both_gels_along_the_push(rig):
    r = rig("air", "world.object=board_eraser", "tactile.left.noise_mm=0",
            "tactile.right.noise_mm=0")
    w = r.world
    pb.setGravity(0, 0, 0, physicsClientId=w.client)
    w.disturbances.append(Disturbance("constant", np.array([0, 0, 2.0]), np.zeros(3), 0, 1e9, 1, 0))
    w.advance(0.3)
    feats = [sensor_features(s.read()) for _, s in r.tactile()]
    for (role, s), f in zip(r.tactile(), feats):
        s1_hand = R_HC[s.side] @ f.s1_mm
        assert s1_hand[2] > 0.01, role         # markers dragged up, with the object
    h = hand_features(feats, [R_HC[s.side] for _, s in r.tactile()], np.array([0, 1.0, 0]), 1.0)
    assert h.s1_tangential_mm[2] == pytest.approx(h.slip_mm, rel=0.1)


def test_gravity_torque_on_a_loosened_grasp_raises_S2_before_it_turns(rig):
    r = rig("air", "world.object=glue_bottle", "tactile.left.noise_mm=0",
            "tactile.right.noise_mm=0")
    g, w, pose = r.get("gripper"), r.world, r.get("pose")
    R0 = pose.read().rotation
    sensors = [s for _, s in r.tactile()]
    s2, angle = [], []
    force = 10.0
    while force > 2.0:
        force -= 0.1
        g.set_force(force)
        w.advance(1 / 30)
        f = [sensor_features(s.read()) for s in sensors]
        s2.append(hand_features(f, [R_HC[s.side] for s in sensors], np.array([0, 1.0, 0]), 1.0).s2_mm)
        angle.append(math.degrees(rotvec_from_matrix(pose.read().rotation @ R0.T)[1]))
        if angle[-1] > 10:
            break
    assert angle[-1] > 10, "the bottle never turned"
    onset = next(i for i, a in enumerate(angle) if a > 1.0)
    assert max(s2[:onset + 1]) > 0.02          # twist built up by the time it starts turning
    assert s2[onset] > 5 * abs(s2[0])


def test_emulated_normals_follow_a_curved_contact_and_stay_flat_on_a_face(rig):
    on = ("tactile.left.normals=true", "tactile.right.normals=true")
    tilt = {}
    for obj in ("mouse", "board_eraser"):
        r = rig("air", f"world.object={obj}", *on)
        r.world.advance(0.2)
        for role, sensor in r.tactile():
            f = sensor.read()
            assert np.allclose(np.linalg.norm(f.normals, axis=1), 1.0)
            touch = f.displacements_mm[:, 2] < -0.02
            assert touch.any() and np.all(f.normals[~touch] == [0.0, 0.0, 1.0])
            tilt[obj, role] = math.degrees(math.acos(min(1.0, f.normals[touch][:, 2].min())))
    assert all(tilt["mouse", role] > 2.0 for role in ("tactile.left", "tactile.right"))
    assert all(tilt["board_eraser", role] < 0.5 for role in ("tactile.left", "tactile.right"))
    plain = rig("air", "world.object=mouse")
    plain.world.advance(0.1)
    assert all(s.read().normals is None for _, s in plain.tactile())   # off by default


def _run(*args):
    out = subprocess.run([sys.executable, "-m", "tacframe", "run", *args, "--json", "--quiet"],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode in (0, 1), out.stderr
    return json.loads(out.stdout)


def test_episodes_are_deterministic_for_a_seed():
    a = _run("examples/sim-contact.yaml", "--seed", "3", "--set", "world.object=glue_stick")
    b = _run("examples/sim-contact.yaml", "--seed", "3", "--set", "world.object=glue_stick")
    for k in ("outcome", "final_error_deg", "max_slip_mm", "cycles", "duration_s", "final_force_n"):
        assert a[k] == b[k], k


def test_the_controller_runs_through_the_hardware_interfaces():
    """The method package imports nothing from the simulation, and a whole episode runs through
    the same driver interfaces as a rig: tactile frames, gripper state and arm pose only."""
    code = ("import sys, tacframe.method, tacframe.host; "
            "print(sorted(m for m in sys.modules if 'pybullet' in m))")
    mods = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert mods.stdout.strip() == "[]", mods.stdout
    import inspect
    from tacframe.method.controller import Observation
    assert list(inspect.signature(Observation).parameters) == ["t_s", "frames", "grip", "arm"]
    result = _run("examples/sim-air.yaml", "--set", "world.object=glue_bottle")
    assert result["outcome"] == "success", result


def test_a_gripper_fault_mid_episode_aborts(tacframe_manager):
    """The host sees the simulated drive's fault and aborts (exit 3). (That the drive keeps its
    grip on a fault is the gripper contract's check: tests/plugins/pybullet/test_conformance.py.)"""
    from tacframe import config
    from tacframe.host import Host
    from tacframe.method.params import PHASE_PARAMS, TASK_PARAMS
    import tacframe
    cfg = config.load("examples/sim-air.yaml", tacframe_manager.registry,
                      ["world.object=glue_bottle"], task_params=TASK_PARAMS,
                      phase_params=PHASE_PARAMS)
    class FaultAt:
        @tacframe.hookimpl
        def tacframe_cycle(self, record):
            if record.cycle == 20:
                host.rig.drivers["gripper"].inject_fault("overcurrent")

    host = Host(cfg, tacframe_manager, quiet=True, observers=[FaultAt()])
    res = host.run()
    assert res["outcome"] == "aborted" and "overcurrent" in res["reason"]
    assert res["exit_code"] == 3


def test_a_slim_light_object_does_not_rock_against_the_table(tacframe_manager):
    """The physics step is fine enough for the glue stick (30 g, 3.8e-6 kg·m² about its axis):
    pushed against the table it turns without rocking about its own axis. At 1/240 s its tip
    contact flipped its friction every step and the stick rocked at a median 8.5°/s until it
    slid out of the grasp (docs/simulation.md)."""
    from tacframe import config
    from tacframe.host import Host
    from tacframe.method.params import PHASE_PARAMS, TASK_PARAMS
    import tacframe
    cfg = config.load("examples/sim-contact.yaml", tacframe_manager.registry,
                      ["world.object=glue_stick"], task_params=TASK_PARAMS,
                      phase_params=PHASE_PARAMS)
    rates = []

    class RollRate:
        @tacframe.hookimpl
        def tacframe_cycle(self, record):
            w = host.world
            _, omega = pb.getBaseVelocity(w.object_body, physicsClientId=w.client)
            rates.append(abs(math.degrees(w.object_pose()[1][:, 0] @ np.array(omega))))

    host = Host(cfg, tacframe_manager, quiet=True, observers=[RollRate()])
    res = host.run()
    assert res["outcome"] == "success", res
    assert np.median(rates) < 3.0
