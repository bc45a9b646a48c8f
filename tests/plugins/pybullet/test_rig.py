"""The PyBullet drivers on real physics, what is PyBullet's own: the pads' dynamics, the closing,
the contact layout, whole episodes through the hardware interfaces (what holds in every engine:
tests/plugins/sim; the scene: test_objects.py)."""
import json
import math
import subprocess
import sys

import numpy as np
import pybullet as pb
import pytest

from tacframe.method.features import hand_features, sensor_features
from tacframe.sim.hand import R_HC

from ..rigs import host_of

OBJECTS = ["board_eraser", "glue_bottle", "glue_stick", "mouse", "stapler"]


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


@pytest.mark.parametrize("obj", ["glue_bottle", "glue_stick", "mouse", "stapler"])
def test_the_pads_close_onto_a_rigid_object_without_sinking_into_it(rig, obj):
    """The pads approach at a closing speed (world.closing_speed_mm_s) rather than under the bare
    grasp force: driven by the force alone they hit at about 1 m/s and sank 1.7 mm into the
    stapler's base plate, where they stayed, with 12 and 14 N on the pads for 10 N. Measured on
    the rigid box, which has no compliance of its own to sink by (the tiles' sinking is their
    load's share of the gel's stiffness: test_pad_tiles.py)."""
    from tacframe_pybullet.drivers import pad_contacts
    r = rig("air", f"world.object={obj}", "world.pad_face_tiles=0")
    w = r.world
    w.advance(0.5)
    for side in (0, 1):
        cps = pad_contacts(w, side)
        assert cps, f"pad {side} lost the {obj}"
        assert min(cp[8] for cp in cps) > -2e-4                  # penetration under 0.2 mm
        assert sum(cp[9] for cp in cps) == pytest.approx(10.0, rel=0.05)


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


def test_a_box_sliding_through_the_grip_shears_the_gels_more_than_d_lim(rig):
    """The reason for the default d_lim (tacframe.method.params), its upper side: a box face
    sliding through a 10 N grip shears the gels more than d_lim, both the paper's fixed one and
    the default's share of the indentation (the lower side, a held mouse's own weight:
    tests/plugins/sim). If the tactile model or the physics moves it, this says so."""
    from tacframe.method.params import TASK_PARAMS
    from tacframe.params import default_of
    d_lim = default_of(TASK_PARAMS, "slip_threshold_mm")

    def hand(r):
        feats = [sensor_features(s.read()) for _, s in r.tactile()]
        return hand_features(feats, [R_HC[s.side] for _, s in r.tactile()],
                             np.array([0, 1.0, 0]), 1.0)

    quiet = ("tactile.left.noise_mm=0", "tactile.right.noise_mm=0")
    eraser = rig("air", "world.object=board_eraser", "world.grasp_offset_fraction=0", *quiet)
    w = eraser.world
    pb.setGravity(0, 0, 0, physicsClientId=w.client)
    pos, _ = w.object_pose()                         # the eraser pinned where it is; the hand
    pb.createConstraint(w.obj.body, -1, -1, -1, pb.JOINT_POINT2POINT, [0, 0, 0], [0, 0, 0],
                        pos.tolist(), physicsClientId=w.client)   # drags the pads over it
    eraser.get("arm").translate(np.array([0.004, 0.0, 0.0]), 0.005)
    w.advance(0.6)
    feats = hand(eraser)
    assert feats.slip_mm > d_lim                      # measured 0.214 mm
    ratio = default_of(TASK_PARAMS, "slip_threshold_ratio")
    assert feats.slip_mm > 2 * ratio * feats.indentation_mm     # utilisation 0.90


def _run(*args):
    out = subprocess.run([sys.executable, "-m", "tacframe", "run", *args, "--json", "--quiet"],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode in (0, 1), out.stderr
    return json.loads(out.stdout)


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
    import tacframe

    class FaultAt:
        @tacframe.hookimpl
        def tacframe_cycle(self, record):
            if record.cycle == 20:
                host.rig.drivers["gripper"].inject_fault("overcurrent")

    host = host_of(tacframe_manager, "examples/sim-air.yaml", "world.object=glue_bottle",
                 observers=[FaultAt()])
    res = host.run()
    assert res["outcome"] == "aborted" and "overcurrent" in res["reason"]
    assert res["exit_code"] == 3


def test_a_slim_light_object_does_not_rock_against_the_table(tacframe_manager):
    """The physics step is fine enough for the glue stick (30 g, 3.8e-6 kg·m² about its axis):
    pushed against the table it turns without rocking about its own axis. At 1/240 s its tip
    contact flipped its friction every step and the stick rocked at a median 8.5°/s until it
    slid out of the grasp (docs/simulation.md). Measured on the rigid box, whose contact is the
    engine's alone; the stick rolls a little more on the compliant tiles (docs/simulation.md)."""
    import tacframe
    rates = []

    class RollRate:
        @tacframe.hookimpl
        def tacframe_cycle(self, record):
            w = host.world
            _, omega = pb.getBaseVelocity(w.object_body, physicsClientId=w.client)
            rates.append(abs(math.degrees(w.object_pose()[1][:, 0] @ np.array(omega))))

    host = host_of(tacframe_manager, "examples/sim-contact.yaml", "world.object=glue_stick",
                 "world.pad_face_tiles=0", observers=[RollRate()])
    res = host.run()
    assert res["outcome"] == "success", res
    assert np.median(rates) < 3.0


def test_the_early_stop_brings_a_swing_to_rest_at_the_target(tacframe_manager):
    """With the paper's fixed d_lim and its three-angle n_coor, the glue bottle in the air breaks
    away and swings through the window at up to 370°/s. Stopped on its first sample inside it (the
    paper: ``stop_lead_s: null``) and held at its first grip, 10 N, it coasts past the target in
    about half the seeds; stopped one lead early and held at the grip's maximum (the defaults),
    it comes to rest inside the window. Where it comes to rest short of the window, the method
    waits (no command, the hold force) until it rests, then goes on. Eight seeds each: a swing
    is chaotic, and another CPU's rounding ends it differently (docs/simulation.md,
    "Reproducibility")."""
    import tacframe
    commanded = []

    class Commands:
        @tacframe.hookimpl
        def tacframe_cycle(self, record):
            commanded.append((record.t_s, record.command is not None, record.hold))

    def runs(*sets, observers=()):
        out = []
        for seed in range(1, 9):
            commanded.clear()
            host = host_of(tacframe_manager, "examples/sim-air.yaml", "world.object=glue_bottle",
                         "task.slip_threshold_ratio=null", "task.n_coor_about_pivot_axis=false",
                         *sets, observers=observers, seed=seed)
            out.append((host.run(), host.events, list(commanded)))
        return out

    def phases(episodes):
        return [(res["outcome"], res["phases"][0]) for res, _, _ in episodes]

    paper = runs("task.stop_lead_s=null", "task.stop_within_deg=null", "task.hold_force_n=10")
    swings = [res for res, _, _ in paper if res["outcome"] == "success"
              and res["phases"][0]["final_rate_deg_s"] > 50.0]
    assert len(swings) >= 6, phases(paper)                     # it arrives swinging
    assert sum(res["held"] for res, _, _ in paper) <= 4, phases(paper)
    shipped = runs(observers=[Commands()])
    assert sum(res["held"] for res, _, _ in shipped) >= 7, phases(shipped)
    stopped = resumed = 0
    for res, events, cycles in shipped:
        stops = [e["t_s"] for e in events if e["kind"] == "early_stop"]
        resumes = [e["t_s"] for e in events if e["kind"] == "resume"]
        stopped += bool(stops)
        for t_stop, t_resume in zip(stops, resumes):
            resumed += 1
            waiting = [c for c in cycles if t_stop < c[0] < t_resume]
            assert waiting and not any(cmd for _, cmd, _ in waiting)      # the method waited
            assert all(hold for _, _, hold in waiting)
            after = next(c for c in cycles if c[0] > t_resume)
            assert after[1]                                               # and went on
    assert stopped >= 3 and resumed >= 1, (stopped, resumed)
