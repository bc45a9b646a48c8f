"""The MuJoCo drivers: their kinds' conformance suites, and what is MuJoCo's own (the model's
contacts and pairs, the closing, the contact layout, obstacles, the charger's cable, errors)."""
import math

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco", reason="needs the mujoco extra")

from tacframe import config  # noqa: E402
from tacframe.errors import ConfigError, ObjectRefused  # noqa: E402
from tacframe.method.params import PHASE_PARAMS, TASK_PARAMS  # noqa: E402
from tacframe.testing import (ArmContract, GripperContract, Harness, PoseSourceContract,  # noqa: E402
                              TactileSensorContract)

from .conftest import open_rig  # noqa: E402


def _manager():
    from tacframe.plugins import default_manager
    return default_manager()


class TestMuJoCoTactile(TactileSensorContract):
    def make(self):
        r = open_rig(_manager(), "air", "world.object=board_eraser")
        return Harness(r.drivers["tactile.left"], lambda: r.world.advance(1 / 30), r.world.close)


class TestMuJoCoGripper(GripperContract):
    def make(self):
        r = open_rig(_manager(), "air", "world.object=board_eraser", open_roles=())
        g = r.drivers["gripper"]
        return Harness(g, lambda: r.world.advance(1 / 30), r.world.close, fault=g.inject_fault,
                       held_force_n=lambda: 0.5 * sum(g.pad_forces_n()))


class TestMuJoCoFloatingArm(ArmContract):
    def make(self):
        r = open_rig(_manager(), "air", "world.object=board_eraser")
        arm = r.drivers["arm"]
        return Harness(arm, lambda: r.world.advance(1 / 30), r.world.close,
                       extras={"period_s": 1 / 30, "max_speed_m_s": arm.max_speed_m_s,
                               "max_angular_speed_deg_s": math.degrees(arm.max_ang_rad_s)})


class TestMuJoCoPose(PoseSourceContract):
    def make(self):
        r = open_rig(_manager(), "air", "world.object=board_eraser")
        return Harness(r.drivers["pose"], lambda: r.world.advance(1 / 30), r.world.close)


def test_the_object_touches_only_through_its_pairs_with_multiplied_friction(rig):
    """Each pair's friction is the product of the two surfaces', as in PyBullet; the pads add
    the gel patch's torsion (condim 4), the table and obstacles none."""
    from tacframe.sim.hand import PAD_SPIN_M
    r = rig("air", "world.object=glue_bottle",
            "world.obstacles=[{shape: box, position_m: [0.3, 0, 0.05], size_m: [0.1, 0.1, 0.1], "
            "friction: 0.5}]")
    m = r.world.model
    assert not np.any(m.geom_contype) and not np.any(m.geom_conaffinity)
    names = {(m.geom(m.pair_geom1[i]).name, m.geom(m.pair_geom2[i]).name): i
             for i in range(m.npair)}
    mu = 0.6
    for pad in ("pad_left", "pad_right"):
        i = names[pad, "object_0"]
        assert m.pair_dim[i] == 4
        assert m.pair_friction[i][:3] == pytest.approx([mu, mu, PAD_SPIN_M * mu])
    assert m.pair_friction[names["table", "object_0"]][:2] == pytest.approx([0.6 * mu] * 2)
    assert m.pair_friction[names["obstacle0", "object_0"]][:2] == pytest.approx([0.5 * mu] * 2)


@pytest.mark.parametrize("obj", ["glue_bottle", "glue_stick", "mouse", "stapler"])
def test_the_pads_close_onto_the_object_at_the_grasp_force(rig, obj):
    r = rig("air", f"world.object={obj}")
    w = r.world
    w.advance(0.5)
    for side in (0, 1):
        pos, normal, force, fn = w.pad_contacts(side)
        assert len(fn), f"pad {side} lost the {obj}"
        assert fn.sum() == pytest.approx(10.0, rel=0.05)
    depth = [w.data.contact[i].dist for i in range(w.data.ncon)
             if w.data.contact[i].geom1 in w.pad_geoms.values()]
    assert min(depth) > -5e-4                    # the soft contact sinks under 0.5 mm


@pytest.mark.parametrize("obj, end, lever_min_m, lever_max_m", [
    ("board_eraser", "long", 0.045, 0.07), ("board_eraser", "short", 0.0, 0.012),
    ("glue_bottle", "long", 0.04, 0.07), ("glue_bottle", "short", 0.0, 0.015)])
def test_the_contact_layout_rests_the_chosen_end_on_the_table(rig, obj, end, lever_min_m,
                                                              lever_max_m):
    r = rig("contact", f"world.object={obj}", f"world.contact_end={end}")
    w = r.world
    fromto = np.zeros(6)
    gap = mujoco.mj_geomDistance(w.model, w.data, w.model.geom("table").id,
                                 w.model.geom("object_0").id, 0.01, fromto)
    assert 0.0 <= gap < 0.002, "the object's low end is at the table"
    lever = abs(fromto[3] - w.hand_pose()[0][0])
    assert lever_min_m < lever < lever_max_m


def test_the_charger_cable_pulls_the_charger_toward_its_anchor(rig):
    """The charger's cable (tacframe.sim.disturbances.CHARGER_CABLE), taut from the held plug to
    its anchor on the table behind it, pulls with k (d - rest), about 0.14 N."""
    from tacframe.sim.disturbances import CHARGER_CABLE
    pulled = rig("air", "world.object=charger")
    free = rig("air", "world.object=charger", "world.charger_cable=false")
    for r in (pulled, free):
        r.world.advance(0.1)
    w = pulled.world
    force = w.data.xfrc_applied[w.body_object, :3]
    toward = np.asarray(CHARGER_CABLE["anchor_m"]) - w.object_pose()[0]
    assert force @ toward / np.linalg.norm(toward) == pytest.approx(np.linalg.norm(force), rel=0.05)
    assert 0.08 < np.linalg.norm(force) < 0.25
    assert not free.world.data.xfrc_applied.any()


def test_an_obstacle_stops_the_object(rig):
    """A box under the air layout's long end: released from the hand, the object rests on it."""
    r = rig("air", "world.object=board_eraser",
            "world.obstacles=[{shape: box, position_m: [0.05, 0, 0.1], size_m: [0.1, 0.1, 0.2]}]")
    w = r.world
    w.data.ctrl[:] = 2.0                       # open the pads: the eraser falls onto the box
    w.advance(1.0)
    assert w.object_pose()[0][2] > 0.19


def test_a_too_wide_object_is_refused_naming_the_key(rig):
    with pytest.raises(ObjectRefused) as e:
        rig("air", "world.object=mouse", "world.object_size_scale=2.0")
    assert e.value.key == "world.object" and "too wide" in str(e.value)


def test_an_unknown_object_names_the_key(rig):
    with pytest.raises(ConfigError) as e:
        rig("air", "world.object=glue_botle")
    assert e.value.key == "world.object" and "did you mean 'glue_bottle'" in str(e.value)


def test_the_engine_settings_are_checked(tacframe_manager):
    with pytest.raises(ConfigError) as e:
        config.load("examples/mujoco-air.yaml", tacframe_manager.registry,
                    ["world.contact_solimp=[0.9, 1.5, 0.001]"], task_params=TASK_PARAMS,
                    phase_params=PHASE_PARAMS)
    assert e.value.key == "world.contact_solimp"
    with pytest.raises(ConfigError) as e:
        config.load("examples/mujoco-air.yaml", tacframe_manager.registry, ["world.cone=round"],
                    task_params=TASK_PARAMS, phase_params=PHASE_PARAMS)
    assert e.value.key == "world.cone"


def test_the_picture_of_the_final_state_is_written(tmp_path, tacframe_manager):
    """world.picture_path renders through MuJoCo's offscreen context, with no display."""
    pytest.importorskip("matplotlib", reason="needs the plot extra")
    r = open_rig(tacframe_manager, "air", "world.object=stapler",
             f"world.picture_path={tmp_path / 'final.png'}", open_roles=())
    r.world.close()
    assert r.world.last_picture == str(tmp_path / "final.png")
    import matplotlib.image
    img = matplotlib.image.imread(r.world.last_picture)
    assert img.shape[:2] == (480, 640) and img[..., :3].std() > 0.05    # a scene, not a blank


def test_the_insert_scenario_runs_on_mujoco(tacframe_manager):
    """The same example config with MuJoCo's drivers: the charger pushed 15 mm into the socket
    of four fixed boxes, its cable pulling (examples/sim-insert.yaml)."""
    from tacframe.host import Host
    drivers = ["world.driver=mujoco", "tactile.left.driver=mujoco", "tactile.right.driver=mujoco",
               "gripper.driver=mujoco", "arm.driver=mujoco_floating", "pose.driver=mujoco"]
    cfg = config.load("examples/sim-insert.yaml", tacframe_manager.registry, drivers,
                      task_params=TASK_PARAMS, phase_params=PHASE_PARAMS)
    res = Host(cfg, tacframe_manager, seed=1, quiet=True).run()
    assert res["outcome"] == "success" and "inserted" in res["reason"], res


@pytest.mark.parametrize("grip_n, low_mm, high_mm", [(2.0, 0.2, 0.45), (10.0, 1.2, 2.0)])
def test_the_eraser_is_as_compliant_as_its_spec(rig, grip_n, low_mm, high_mm):
    """1500 N/m at each of the face's 4 contact points, as Bullet applies it: held at the
    centre of mass, the pads sink about grip / 6000 N/m into the eraser (PyBullet: 0.35 mm at
    2 N, 1.68 mm at 10 N), not the 0.06 and 0.27 mm of MuJoCo's default impedance."""
    r = rig("air", "world.object=board_eraser", "world.grasp_offset_fraction=0")
    w, g = r.world, r.drivers["gripper"]
    g.open()
    g.set_force(grip_n)
    w.advance(0.5)
    sunk_mm = 1000.0 * (r.world.size_m[1] / 2 - w.data.qpos[w.pad_qpos[0]])
    assert low_mm < sunk_mm < high_mm
