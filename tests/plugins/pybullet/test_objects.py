"""The PyBullet world's scene on real physics: each object's defining property, the variations
the robustness sweep draws (centre of mass, stiffness), URDF objects, obstacles and disturbances,
and the errors a bad one gives."""
import dataclasses
import subprocess
import sys
from pathlib import Path

import numpy as np
import pybullet as pb
import pytest

from tacframe.errors import ConfigError


def test_the_bottle_centre_of_mass_really_moves(rig):
    r = rig("air", "world.object=glue_bottle", "world.air_tilt_deg=30")
    w = r.world
    j = w.obj.inner_joint
    w.advance(1.0)
    q = pb.getJointState(w.object_body, j, physicsClientId=w.client)[0]
    # Tilted 30° with the +x end raised: the liquid runs down toward -x, to its end stop.
    assert q < -0.02


def _lengthwise_slide(spec) -> float:
    """Push a stick lying on a μ = 1 floor along its axis with 80 % of its isotropic friction."""
    from tacframe_pybullet.objects import spawn_builtin
    c = pb.connect(pb.DIRECT)
    try:
        pb.setGravity(0, 0, -9.81, physicsClientId=c)
        floor = pb.createMultiBody(0, pb.createCollisionShape(pb.GEOM_BOX, halfExtents=[1, 1, 0.01],
                                                              physicsClientId=c), -1, [0, 0, -0.01],
                                   physicsClientId=c)
        pb.changeDynamics(floor, -1, lateralFriction=1.0, physicsClientId=c)
        body = spawn_builtin(c, spec, [0, 0, spec.size_m[1] / 2], [0, 0, 0, 1]).body
        for _ in range(60):
            pb.stepSimulation(physicsClientId=c)
        x0 = pb.getBasePositionAndOrientation(body, physicsClientId=c)[0][0]
        push = 0.8 * spec.friction * spec.mass_kg * 9.81
        for _ in range(120):
            pos = pb.getBasePositionAndOrientation(body, physicsClientId=c)[0]
            pb.applyExternalForce(body, -1, [push, 0, 0], pos, pb.WORLD_FRAME, physicsClientId=c)
            pb.stepSimulation(physicsClientId=c)
        return abs(pb.getBasePositionAndOrientation(body, physicsClientId=c)[0][0] - x0)
    finally:
        pb.disconnect(c)


def test_each_object_has_its_defining_property(rig):
    from tacframe.sim.objects import BUILTIN
    eraser = rig("air", "world.object=board_eraser").world
    info = pb.getDynamicsInfo(eraser.object_body, -1, physicsClientId=eraser.client)
    assert info[9] == pytest.approx(BUILTIN["board_eraser"].contact_stiffness_n_m)  # compliant
    assert _lengthwise_slide(BUILTIN["glue_stick"]) > 1e-3    # textured: ridges slip lengthwise
    assert _lengthwise_slide(dataclasses.replace(BUILTIN["glue_stick"],
                                                 anisotropic_friction=None)) < 1e-4
    mouse = rig("air", "world.object=mouse").world
    mouse.advance(0.2)
    cps = pb.getContactPoints(bodyA=mouse.object_body, bodyB=mouse.hand, linkIndexB=0,
                              physicsClientId=mouse.client)
    normals = np.array([c[7] for c in cps])
    # curved: the normal tilts off the pad, and it meets a few of the tiled face's points (a flat
    # face, the eraser's, meets all 64 of the 16 tiles' corners)
    assert len(cps) <= 8 and abs(normals[:, 0]).max() > 0.02
    stapler = rig("air", "world.object=stapler").world
    com = np.array(pb.getDynamicsInfo(stapler.object_body, -1, physicsClientId=stapler.client)[3])
    assert abs(com[0]) > 0.01                                # the mass sits off the middle


def _along_long_axis_from_grasp_mm(w) -> tuple[float, float]:
    """(centre of mass, geometric centre) from the grasp centre along the object's long axis."""
    hand, _ = w.hand_pose()
    com, R_GK = w.object_pose()
    lo, hi = pb.getAABB(w.object_body, -1, physicsClientId=w.client)
    middle = (np.array(lo) + np.array(hi)) / 2
    return (1000 * float((R_GK.T @ (com - hand))[0]), 1000 * float((R_GK.T @ (middle - hand))[0]))


@pytest.mark.parametrize("obj", ["glue_bottle", "mouse", "stapler"])
@pytest.mark.parametrize("scenario", ["air", "contact"])
def test_a_shifted_centre_of_mass_changes_the_lever_not_the_grasp(rig, obj, scenario):
    com0, mid0 = _along_long_axis_from_grasp_mm(rig(scenario, f"world.object={obj}").world)
    for shift in (0.05, -0.05):
        w = rig(scenario, f"world.object={obj}", f"world.object_com_shift_fraction={shift}").world
        com, mid = _along_long_axis_from_grasp_mm(w)
        length_mm = 1000 * w.obj.size_m[0]
        assert mid == pytest.approx(mid0, abs=0.05)           # the pads hold the same place
        # the lever grows by the shift when it points away from the grasp, shrinks toward it
        assert abs(com) - abs(com0) == pytest.approx(shift * length_mm, abs=0.05)
    if obj == "glue_bottle":           # the liquid's travel is centred on the shifted mass too
        j = w.obj.inner_joint
        link = pb.getLinkState(w.object_body, j, physicsClientId=w.client)[0]
        travel_mm = 1000 * pb.getJointState(w.object_body, j, physicsClientId=w.client)[0]
        hand, _ = w.hand_pose()
        _, R_GK = w.object_pose()
        origin_mm = 1000 * (R_GK.T @ (np.array(link) - hand))[0] - travel_mm
        assert origin_mm == pytest.approx(com, abs=0.5)


def test_the_stiffness_scale_reaches_a_compliant_object_and_leaves_a_rigid_one(rig):
    from tacframe.sim.objects import BUILTIN
    eraser = rig("air", "world.object=board_eraser", "world.object_stiffness_scale=0.5").world
    info = pb.getDynamicsInfo(eraser.object_body, -1, physicsClientId=eraser.client)
    assert info[9] == pytest.approx(0.5 * BUILTIN["board_eraser"].contact_stiffness_n_m)
    rigid = [pb.getDynamicsInfo(rig("air", "world.object=stapler", f"world.object_stiffness_scale"
                                          f"={k}").world.object_body, -1)[9] for k in (0.5, 1.0)]
    assert rigid[0] == rigid[1]


def test_object_model_parameters_on_a_urdf_are_refused(rig):
    import pybullet_data
    path = f"{pybullet_data.getDataPath()}/lego/lego.urdf"
    with pytest.raises(ConfigError, match="built-in objects only") as err:
        rig("air", f"world.object={path}", "world.object_com_shift_fraction=0.02")
    assert err.value.key == "world.object_com_shift_fraction"


def test_urdf_objects_load_with_a_derived_grasp(rig):
    import pybullet_data
    path = f"{pybullet_data.getDataPath()}/jenga/jenga.urdf"
    r = rig("air", f"world.object={path}")
    assert r.world.obj.size_m[0] >= r.world.obj.size_m[2] >= r.world.obj.size_m[1]
    r.world.advance(0.2)
    assert r.get("gripper").state().force_n > 1.0


def test_a_bad_object_is_a_clear_error(rig, tmp_path):
    with pytest.raises(ConfigError, match="did you mean 'stapler'"):
        rig("air", "world.object=stapeler")
    with pytest.raises(ConfigError, match="no URDF file"):
        rig("air", f"world.object={tmp_path}/missing.urdf")
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'></robot>")
    with pytest.raises(ConfigError, match="bad.urdf: not a URDF file: mismatched tag") as err:
        rig("air", f"world.object={bad}")
    assert err.value.key == "world.object"


@pytest.mark.parametrize("spec, half_extents_m", [
    ("{shape: box, size_m: [0.04, 0.06, 0.10], position_m: [0.3, 0, 0.05]}", (0.02, 0.03, 0.05)),
    ("{shape: cylinder, radius_m: 0.02, length_m: 0.10, position_m: [0.3, 0, 0.05]}",
     (0.02, 0.02, 0.05)),
    ("{shape: cylinder, radius_m: 0.02, length_m: 0.10, position_m: [0.3, 0, 0.05], "
     "rpy_deg: [90, 0, 0]}", (0.02, 0.05, 0.02)),          # lying along y
    ("{shape: sphere, radius_m: 0.03, position_m: [0.3, 0, 0.05], friction: 0.9}",
     (0.03, 0.03, 0.03)),
])
def test_obstacles_of_each_shape_stand_where_they_are_put(rig, spec, half_extents_m):
    w = rig("contact", "world.object=glue_stick", f"world.obstacles=[{spec}]").world
    (body,) = w.obstacles
    lo, hi = (np.array(v) for v in pb.getAABB(body, -1, physicsClientId=w.client))
    assert (hi + lo) / 2 == pytest.approx([0.3, 0.0, 0.05], abs=2e-3)
    assert (hi - lo) / 2 == pytest.approx(half_extents_m, abs=2e-3)   # AABB margin and facets
    mu = pb.getDynamicsInfo(body, -1, physicsClientId=w.client)[1]
    assert mu == pytest.approx(0.9 if "friction" in spec else 0.6)
    assert pb.getDynamicsInfo(body, -1, physicsClientId=w.client)[0] == 0.0   # fixed


def test_a_urdf_obstacle_is_fixed_where_it_is_put(rig):
    import pybullet_data
    path = f"{pybullet_data.getDataPath()}/cube.urdf"             # a 1 m cube, scaled
    w = rig("contact", "world.object=glue_stick",
            f"world.obstacles=[{{shape: urdf, path: {path}, scale: 0.1, "
            f"position_m: [0.3, 0, 0.05]}}]").world
    (body,) = w.obstacles
    lo, hi = (np.array(v) for v in pb.getAABB(body, -1, physicsClientId=w.client))
    assert (hi - lo) == pytest.approx([0.1, 0.1, 0.1], abs=3e-3)
    w.advance(0.5)
    assert pb.getBasePositionAndOrientation(body, physicsClientId=w.client)[0] == \
        pytest.approx((0.3, 0.0, 0.05), abs=1e-9)


@pytest.mark.parametrize("spec, key, message", [
    ("{shape: cone, position_m: [0, 0, 0]}", "world.obstacles.0.shape", "unknown shape 'cone'"),
    ("{shape: cylindre, radius_m: 0.1, length_m: 0.1, position_m: [0, 0, 0]}",
     "world.obstacles.0.shape", "did you mean 'cylinder'"),
    ("{shape: sphere, position_m: [0, 0, 0]}", "world.obstacles.0.radius_m", "missing"),
    ("{shape: sphere, radius_m: -1, position_m: [0, 0, 0]}", "world.obstacles.0.radius_m",
     "positive number"),
    ("{shape: box, size_m: [1, 1], position_m: [0, 0, 0]}", "world.obstacles.0.size_m",
     "three numbers"),
    ("{shape: box, size_m: [1, 1, 1]}", "world.obstacles.0.position_m", "missing"),
    ("{shape: box, size_m: [1, 0, 1], position_m: [0, 0, 0]}", "world.obstacles.0.size_m.1",
     "positive number"),
    ("{shape: box, size_m: [1, 1, 1], position_m: [0, 0, 0], radius_m: 1}",
     "world.obstacles.0.radius_m", "unknown key for a box obstacle"),
    ("{shape: urdf, path: /nowhere.urdf, position_m: [0, 0, 0]}", "world.obstacles.0.path",
     "no URDF file"),
])
def test_a_bad_obstacle_names_its_key(rig, spec, key, message):
    with pytest.raises(ConfigError, match=message) as err:
        rig("contact", "world.object=glue_stick", f"world.obstacles=[{spec}]")
    assert err.value.key == key


@pytest.mark.parametrize("spec, key, message", [
    ("{type: constant, forse_n: [0, 0, 1]}", "world.disturbances.0.forse_n", "did you mean 'force_n'"),
    ("{type: wind}", "world.disturbances.0.type", "unknown type 'wind'"),
    ("{type: sine, force_n: [0, 1], frequency_hz: 2}", "world.disturbances.0.force_n",
     "three numbers"),
    ("{type: random, std_n: -0.1}", "world.disturbances.0.std_n", "number >= 0"),
    ("{type: cable, stiffness_n_m: 2}", "world.disturbances.0.anchor_m", "missing"),
    ("{type: random, std_n: 0.1, frequency_hz: 3}", "world.disturbances.0.frequency_hz",
     "unknown key for a random disturbance"),
])
def test_a_bad_disturbance_names_its_key(rig, spec, key, message):
    with pytest.raises(ConfigError, match=message) as err:
        rig("air", f"world.disturbances=[{spec}]")
    assert err.value.key == key


def test_tacframe_check_catches_a_bad_obstacle_with_its_line(tmp_path):
    cfg = tmp_path / "scene.yaml"
    text = Path("examples/charger-demo.yaml").read_text().replace(
        "{size_m: [0.06, 0.10, 0.25]", "{shape: cylinder, radius_m: 0.03, size_m: [0.06, 0.10, 0.25]")
    cfg.write_text(text)
    line = next(i for i, l in enumerate(text.splitlines(), 1) if "shape: cylinder" in l)
    r = subprocess.run([sys.executable, "-m", "tacframe", "check", str(cfg)],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2
    assert f"{cfg}:{line}: world.obstacles.0.size_m: unknown key for a cylinder obstacle" in \
        r.stderr + r.stdout
