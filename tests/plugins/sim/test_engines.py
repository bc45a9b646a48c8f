"""The simulated rig on real physics, the same in every engine: force tracking, the Coulomb
load of a held object, the finger coupling, the arm's motion, the gels' signs, whole episodes
and determinism (engine-specific checks: tests/plugins/pybullet, tests/plugins/mujoco)."""
import json
import math
import subprocess
import sys

import numpy as np
import pytest

from tacframe.geometry import rotvec_from_matrix
from tacframe.method.features import hand_features, sensor_features
from tacframe.sim.disturbances import Disturbance
from tacframe.sim.hand import LEFT, R_HC, RIGHT

from .conftest import ENGINES, example

QUIET = ("tactile.left.noise_mm=0", "tactile.right.noise_mm=0")


def _push(w, force_G) -> Disturbance:
    """A constant force on the object's centre of mass, from now on; change its force_n."""
    d = Disturbance("constant", np.asarray(force_G, float), np.zeros(3), 0.0, 1e9, 1.0, 0.0)
    w.disturbances.append(d)
    return d


@pytest.mark.parametrize("force_n", [3.0, 6.0, 12.0])
def test_the_gripper_applies_the_commanded_force(rig, force_n):
    r = rig("air", "world.object=board_eraser")
    g, w = r.get("gripper"), r.world
    g.set_force(force_n)
    w.advance(0.3)
    w.advance(1 / 30)
    assert g.state().force_n == pytest.approx(force_n, rel=0.03)
    assert 20.0 < g.state().opening_mm < 31.0          # across the 30 mm eraser, pads pressed in


def test_the_pads_contacts_are_read_afresh_after_every_step(rig):
    """The gripper's measured force and the tactile frames share a step's contacts, read once
    for that step: while the grip rises through the drive's lag, every step's reading is new,
    and within a step the gripper and the gels agree with each other."""
    r = rig("air", "world.object=board_eraser", *QUIET)
    g, w = r.get("gripper"), r.world
    w.advance(0.3)
    g.set_force(15.0)
    forces = []
    for _ in range(20):
        w.advance(w.dt)
        forces.append(g.state().force_n)
        assert g.state().force_n == forces[-1]          # the same step: the same contacts
    assert all(b > a for a, b in zip(forces, forces[1:]))
    assert forces[-1] - forces[0] > 1.0                # 20 ms of a 20 ms lag toward +5 N


def _slide_onset_n(rig, obj, grip_n, ramp_to_n=12.0, ramp_s=2.0):
    """Gravity off, grasped at the centre of mass: the push along the pads, ramped, at which the
    object has moved 1 mm relative to the hand (None if it never does)."""
    r = rig("air", f"world.object={obj}", "world.grasp_offset_fraction=0")
    w, g = r.world, r.get("gripper")
    w.set_gravity((0, 0, 0))
    g.set_force(grip_n)
    w.advance(0.5)
    ph, Rh = w.hand_pose()
    rel0 = Rh.T @ (w.object_pose()[0] - ph)
    push = _push(w, np.zeros(3))
    for k in range(int(ramp_s / w.dt)):
        load = ramp_to_n * k * w.dt / ramp_s
        push.force_n = load * Rh[:, 0]
        w.advance(w.dt)
        ph, Rh = w.hand_pose()
        if np.linalg.norm(Rh.T @ (w.object_pose()[0] - ph) - rel0) > 1e-3:
            return load
    return None


def test_a_held_box_slides_at_the_coulomb_load(rig):
    """Pushed along the pads through its centre of mass, the eraser (μ 0.9 × pad 1.0) held at
    4 N starts to slide at 2 μ F = 7.2 N, within 10 %, and not before."""
    assert _slide_onset_n(rig, "board_eraser", 4.0) == pytest.approx(2 * 0.9 * 4.0, rel=0.1)


def test_the_stapler_is_held_at_its_coulomb_load(rig):
    """Its flanks are flush, so both parts meet the pads: pushed through its centre of mass at
    4 N of grip it slides at 2 μ F = 5.6 N (within 10 %), not at the half of it that a 5 mm
    strip of base plate held."""
    assert _slide_onset_n(rig, "stapler", 4.0) == pytest.approx(2 * 0.7 * 4.0, rel=0.1)


def test_the_fingers_are_coupled_so_a_side_load_does_not_shove_the_object(rig):
    r = rig("air", "world.object=glue_stick")
    w = r.world
    w.set_gravity((0, 0, 0))
    _, Rh = w.hand_pose()
    _push(w, 2.0 * Rh[:, 1])
    w.advance(1.0)
    ph, Rh = w.hand_pose()
    y = [float(Rh[:, 1] @ (w.pad_pose(s)[0] - ph)) for s in (LEFT, RIGHT)]
    assert abs(y[0] + y[1]) < 4e-4                 # symmetric, as a linkage keeps them
    assert r.get("gripper").state().force_n == pytest.approx(10.0, rel=0.03)


def test_a_held_mouse_shears_the_gels_less_than_d_lim(rig):
    """The reason for the default d_lim (tacframe.method.params), its lower side: a held mouse's
    own weight at a 6 N grip shears the gels less than d_lim, both the paper's fixed one and the
    default's share of the indentation (the patch's friction utilisation)."""
    from tacframe.method.params import TASK_PARAMS
    from tacframe.params import default_of
    d_lim = default_of(TASK_PARAMS, "slip_threshold_mm")
    ratio = default_of(TASK_PARAMS, "slip_threshold_ratio")
    mouse = rig("air", "world.object=mouse", *QUIET)
    mouse.get("gripper").set_force(6.0)
    mouse.world.advance(1.0)
    feats = [sensor_features(s.read()) for _, s in mouse.tactile()]
    hand = hand_features(feats, [R_HC[s.side] for _, s in mouse.tactile()],
                         np.array([0, 1.0, 0]), 1.0)
    assert 0.03 < hand.slip_mm < d_lim            # PyBullet 0.066 mm (0.110 uncoupled)
    assert hand.slip_mm < 0.5 * ratio * hand.indentation_mm    # PyBullet 0.05, MuJoCo 0.07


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
    arm.rotate(np.array([math.radians(30.0), 0.0, 0.0]))    # stopped part-way through both
    w.advance(0.05)
    arm.stop()
    w.advance(0.3)                               # the hand catches up with the stopped command
    held = arm.pose()
    w.advance(0.5)
    assert np.linalg.norm(arm.pose().position_m - held.position_m) < 5e-4
    assert 0.5 < math.degrees(np.linalg.norm(rotvec_from_matrix(held.rotation @ before.T))) < 29
    assert math.degrees(np.linalg.norm(rotvec_from_matrix(
        arm.pose().rotation @ held.rotation.T))) < 0.3


def test_pushing_a_held_object_shears_both_gels_along_the_push(rig):
    r = rig("air", "world.object=board_eraser", *QUIET)
    w = r.world
    w.set_gravity((0, 0, 0))
    _push(w, [0, 0, 2.0])
    w.advance(0.3)
    feats = [sensor_features(s.read()) for _, s in r.tactile()]
    for (role, s), f in zip(r.tactile(), feats):
        s1_hand = R_HC[s.side] @ f.s1_mm
        assert s1_hand[2] > 0.01, role         # markers dragged up, with the object
    h = hand_features(feats, [R_HC[s.side] for _, s in r.tactile()], np.array([0, 1.0, 0]), 1.0)
    assert h.s1_tangential_mm[2] == pytest.approx(h.slip_mm, rel=0.1)


@pytest.mark.parametrize("obj", ["board_eraser", "duck_vhacd.urdf"])
def test_the_forces_the_gels_are_fed_balance_the_push_on_a_held_object(rig, obj):
    """Gravity off, a held object pushed: what the engine's contacts give the two gels (the
    force on each pad, in its frame C) sums to the push, in every direction. The duck's
    collision shape is a V-HACD compound, whose contacts PyBullet reports the other way round."""
    if obj.endswith(".urdf"):
        obj = f"{pytest.importorskip('pybullet_data').getDataPath()}/{obj}"
        extra = ("world.object_length_mm=150", "world.object_mass_kg=0.1")
    else:
        extra = ()
    r = rig("air", f"world.object={obj}", *extra, *QUIET)
    w = r.world
    w.set_gravity((0, 0, 0))
    w.advance(0.3)
    R_GH = w.hand_pose()[1]
    push = _push(w, np.zeros(3))
    for push_H in ([0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 0.0, -0.8]):
        push.force_n = R_GH @ np.array(push_H)
        w.advance(0.3)
        total_G = np.zeros(3)
        for _, s in r.tactile():
            o_C, R_GP = w.pad_pose(s.side)
            R_GC = R_GP @ s.R_HC
            _, force_C, _ = s.contacts_C(o_C, R_GC)
            total_G += R_GC @ force_C.sum(axis=0)
        assert np.abs(R_GH.T @ total_G - push_H).max() < 0.05, (push_H, R_GH.T @ total_G)


def test_tacframe_check_catches_a_driver_on_the_other_engines_world(engine):
    other = next(e for e in ENGINES if e != engine)
    pytest.importorskip(other, reason=f"needs the {other} extra")
    r = subprocess.run([sys.executable, "-m", "tacframe", "check", example(engine, "air"), "--set",
                        f"tactile.left.driver={other}"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and (f"tactile.left.driver: needs the {other} world: add `world: "
                                  f"{{driver: {other}}}`") in r.stderr, r.stderr


def test_two_tactile_sensors_on_one_pad_are_a_config_error_naming_the_second(rig):
    from tacframe.errors import ConfigError
    with pytest.raises(ConfigError, match="the left pad's gel is already tactile.left") as e:
        rig("air", "tactile.right.pad=left")
    assert e.value.key == "tactile.right.pad"


def test_gravity_torque_on_a_loosened_grasp_raises_S2_before_it_turns(rig):
    r = rig("air", "world.object=glue_bottle", *QUIET)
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
    # from the static twist of the held bottle (PyBullet -0.008 mm, MuJoCo 0.037 mm: MuJoCo's
    # contact forces carry the gravity torque as a moment, PyBullet's spin friction does not)
    assert s2[onset] - s2[0] > 0.1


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


def test_episodes_are_deterministic_for_a_seed(engine):
    path = example(engine, "contact")
    a = _run(path, "--seed", "3", "--set", "world.object=glue_stick")
    b = _run(path, "--seed", "3", "--set", "world.object=glue_stick")
    for k in ("outcome", "final_error_deg", "max_slip_mm", "cycles", "duration_s", "final_force_n"):
        assert a[k] == b[k], k


@pytest.mark.slow
@pytest.mark.parametrize("scenario", ["air", "contact"])
def test_the_control_group_turns_the_glue_bottle(engine, scenario):
    """A whole episode through the hardware interfaces, in each engine and scenario."""
    result = _run(example(engine, scenario), "--seed", "1", "--set", "world.object=glue_bottle")
    assert result["outcome"] == "success", result
