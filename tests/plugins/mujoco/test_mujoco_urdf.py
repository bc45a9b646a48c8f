"""URDF and mesh objects in MuJoCo: measured and grasped as in PyBullet, the contacts MuJoCo's
convex collision makes of them, their inertials, the files it cannot use, and whole episodes."""
import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco", reason="needs the mujoco extra")

from tacframe import config  # noqa: E402
from tacframe.errors import ConfigError, ObjectRefused  # noqa: E402
from tacframe.method.params import PHASE_PARAMS, TASK_PARAMS  # noqa: E402

from .conftest import data_file  # noqa: E402


def test_an_object_the_closed_pads_touch_at_one_point_each_is_refused_in_the_air(rig,
                                                                                pybullet_rig):
    """Development object 173 at 103 mm and 212 g: the map finds the pads' touches spread over
    r = 1.0 mm, so the plan's check passes it (80.1 N·mm at 20 N after its 38° pinch's share,
    against gravity's 66.2 N·mm), but MuJoCo's convex collision touches its hull at one point a
    pad, 60.0 N·mm: it would turn out of the pads as it is let go. PyBullet keeps the map's r;
    in contact the check is the map's in both. The draws are the object bench's, to the last
    digit: which closing direction and end each engine takes turns on the planner's last bits."""
    sets = (f"world.object={data_file('random_urdfs/173/173.urdf')}",
            "world.object_length_mm=103.45930413077794", "world.object_mass_kg=0.21241176617136995")
    with pytest.raises(ObjectRefused) as e:
        rig("air", *sets)
    assert e.value.key == "world.object"
    assert "too heavy for its lever" in str(e.value)
    assert "r = 0.0 mm as the pads touch it once closed" in str(e.value)
    assert pybullet_rig("air", *sets).world.grasp_plan.patch_radius_m > 0.0005
    rig("contact", *sets)


@pytest.mark.parametrize("name", ["jenga/jenga.urdf", "duck_vhacd.urdf", "objects/mug.urdf",
                                  "random_urdfs/000/000.urdf", "random_urdfs/037/037.urdf",
                                  "duck.obj"])
def test_a_urdf_object_measures_as_in_pybullet(rig, pybullet_rig, name):
    """The same file, the same draws: both engines see the same size, mass and friction, the
    same convex pieces (a V-HACD file's objects), and plan the same grasp. A mesh's section reads
    about 2 mm wider in PyBullet: its convex meshes carry a collision margin (1 mm a side here),
    which its rays and contacts meet; MuJoCo's meshes have none. A one-piece mesh with hollows
    (the bare duck, 2108 vertices, 538 of them on its hull) is measured from the points on its
    hull in both. The mug's V-HACD pieces are not quite convex: PyBullet keeps more of their
    vertices as on their hulls than MuJoCo's hull does, and its section lands 3-4 mm wider.
    The plans compared close across the narrowest direction (``world.grasp_rolls=1``): where
    none of the rolled directions gives a straight pivot axis, each engine's own tilts rank
    them (random_urdfs/000 here, in the air: across its narrowest direction 8.1° off in
    PyBullet, 7.5° in MuJoCo, so that PyBullet rolls to a section 7.0° off and MuJoCo does
    not)."""
    sets = (f"world.object={data_file(name)}", "world.object_length_mm=120",
            "world.object_mass_kg=0.1", "world.grasp_rolls=1")
    mj = rig("air", *sets).world
    pb_ = pybullet_rig("air", *sets).world
    gm, gp = mj.geometry, pb_.obj.geometry
    assert gm.size_m == pytest.approx(gp.size_m, abs=1.5e-3)
    assert gm.mass_kg == pytest.approx(gp.mass_kg) == pytest.approx(0.1)
    import pybullet as pb
    assert mj.object_friction == pb.getDynamicsInfo(pb_.obj.body, -1,
                                                    physicsClientId=pb_.client)[1]
    assert mj.grasp_plan.fits == pb_.grasp_plan.fits
    margin = pb_.grasp_plan.width_m - mj.grasp_plan.width_m
    low, high = {"jenga/jenga.urdf": (-2e-4, 2e-4), "objects/mug.urdf": (1.5e-3, 4e-3)}.get(
        name, (1.5e-3, 2.5e-3))
    assert low < margin < high


def test_the_planned_table_point_is_the_same_in_both_engines(rig, pybullet_rig):
    """PlansGrasp: in contact both worlds say where the planned grasp meets the table, from the
    same planner on their own face maps (the jenga block, whose faces are flat in both)."""
    from tacframe.interfaces import PlansGrasp
    sets = (f"world.object={data_file('jenga/jenga.urdf')}",)
    mj, pb_ = rig("contact", *sets).world, pybullet_rig("contact", *sets).world
    assert isinstance(mj, PlansGrasp)
    assert mj.table_offset_m() == pytest.approx(pb_.table_offset_m(), abs=2.5e-3)
    assert mj.table_offset_m()[0] < 0 and mj.table_offset_m()[2] < 0
    assert rig("contact", "world.object=glue_bottle").world.table_offset_m() is None


@pytest.mark.parametrize("geometry", ['<cylinder radius="0.015" length="0.12"/>',
                                      '<sphere radius="0.02"/>',
                                      '<capsule radius="0.014" length="0.09"/>',
                                      '<box size="0.12 0.03 0.03"/>'])
def test_a_primitive_urdf_object_is_felt_by_both_pads(rig, tmp_path, geometry):
    """MuJoCo lists a pair's geoms by type, so a cylinder's, a sphere's or a capsule's contact
    with a box pad names the object first and its normal points toward the pad: each pad still
    carries the grasp force, its normals point into the object and its forces push it back."""
    path = tmp_path / "primitive.urdf"
    path.write_text(f"""<robot name="p"><link name="a">
      <inertial><mass value="0.1"/><inertia ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" ixz="0"
        iyz="0"/></inertial>
      <collision><geometry>{geometry}</geometry></collision></link></robot>""")
    w = rig("air", f"world.object={path}").world
    w.advance(0.5)
    centre = w.object_pose()[0]
    for side in (0, 1):
        pos, normal, force, fn = w.pad_contacts(side)
        assert fn.sum() == pytest.approx(10.0, rel=0.05), f"pad {side}"
        assert w.pad_normal_force(side) == pytest.approx(fn.sum())
        inward = (centre - w.pad_pose(side)[0]) @ normal.T
        assert (inward > 0).all(), "the normals point from the pad into the object"
        assert (np.einsum("ij,ij->i", force, normal) < 0).all(), "the object pushes the pad back"


def test_a_link_without_an_inertial_has_no_mass_and_an_object_without_any_is_an_error(
        rig, tmp_path):
    box = "<collision><geometry><box size='0.12 0.03 0.03'/></geometry></collision>"
    inertial = ("<inertial><mass value='0.1'/><inertia ixx='1e-4' iyy='1e-4' izz='1e-4' "
                "ixy='0' ixz='0' iyz='0'/></inertial>")
    mounted = tmp_path / "mounted.urdf"
    mounted.write_text(f"""<robot name='t'><link name='s'>{inertial}{box}</link>
      <link name='mount'/><joint name='m' type='fixed'><parent link='s'/><child link='mount'/>
      <origin xyz='0.3 0 0'/></joint></robot>""")
    assert rig("air", f"world.object={mounted}").world.geometry.mass_kg == pytest.approx(0.1)
    bare = tmp_path / "bare.urdf"
    bare.write_text(f"<robot name='t'><link name='s'>{box}</link></robot>")
    with pytest.raises(ConfigError) as e:
        rig("air", f"world.object={bare}")
    assert e.value.key == "world.object" and "no link has an <inertial>" in str(e.value)


def _ros_package(root):
    """A ROS package's layout: part/urdf/part.urdf names its mesh package://part/meshes/box.obj."""
    (root / "part" / "meshes").mkdir(parents=True)
    (root / "part" / "urdf").mkdir()
    v = [(sx * 0.06, sy * 0.015, sz * 0.02) for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]
    faces = [(1, 2, 4), (1, 4, 3), (5, 7, 8), (5, 8, 6), (1, 5, 6), (1, 6, 2), (3, 4, 8),
             (3, 8, 7), (1, 3, 7), (1, 7, 5), (2, 6, 8), (2, 8, 4)]
    (root / "part" / "meshes" / "box.obj").write_text(
        "".join(f"v {a} {b} {c}\n" for a, b, c in v)
        + "".join(f"f {a} {b} {c}\n" for a, b, c in faces))
    urdf = root / "part" / "urdf" / "part.urdf"
    urdf.write_text("""<robot name='part'><link name='body'><inertial><mass value='0.1'/>
      <inertia ixx='1e-4' iyy='1e-4' izz='1e-4' ixy='0' ixz='0' iyz='0'/></inertial>
      <collision><geometry><mesh filename='package://part/meshes/box.obj'/></geometry>
      </collision></link></robot>""")
    return urdf


def test_a_package_mesh_is_found_and_a_missing_one_named_in_both_engines(rig, pybullet_rig,
                                                                          tmp_path):
    urdf = _ros_package(tmp_path)
    mj = rig("air", f"world.object={urdf}").world
    pb_ = pybullet_rig("air", f"world.object={urdf}").world
    assert mj.geometry.size_m == pytest.approx([0.12, 0.03, 0.04], abs=1e-6)
    assert pb_.obj.geometry.size_m == pytest.approx(mj.geometry.size_m, abs=1e-6)
    urdf.write_text(urdf.read_text().replace("box.obj", "gone.obj"))
    for make in (rig, pybullet_rig):
        with pytest.raises(ConfigError) as e:
            make("air", f"world.object={urdf}")
        assert e.value.key == "world.object"
        assert "no mesh file at link 'body': package://part/meshes/gone.obj" in str(e.value)


def test_a_file_uri_mesh_is_found_in_both_engines(rig, pybullet_rig, tmp_path):
    """ROS tools write an absolute mesh path as a file:// URI."""
    urdf = _ros_package(tmp_path)
    mesh = urdf.parent.parent / "meshes" / "box.obj"
    urdf.write_text(urdf.read_text().replace("package://part/meshes/box.obj", mesh.as_uri()))
    assert "file:///" in urdf.read_text()
    mj = rig("air", f"world.object={urdf}").world
    pb_ = pybullet_rig("air", f"world.object={urdf}").world
    assert mj.geometry.size_m == pytest.approx([0.12, 0.03, 0.04], abs=1e-6)
    assert pb_.obj.geometry.size_m == pytest.approx(mj.geometry.size_m, abs=1e-6)


def test_a_v_hacd_file_collides_as_its_convex_pieces(rig):
    """The duck's OBJ holds several convex pieces: each is a mesh geom of its own, as PyBullet's
    compound; one hull over all of them would fill the duck's concave parts."""
    w = rig("air", f"world.object={data_file('duck_vhacd.urdf')}").world
    pieces = sorted(w.object_geom_ids)
    assert len(pieces) > 1
    assert all(w.model.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH for g in pieces)


def test_a_placeholder_inertia_is_replaced_by_the_geometry(rig):
    """jenga.urdf says ixx = iyy = izz = 1 kg m² for 50 g: the inertia comes from its box,
    m (b² + c²) / 12 about each axis, unless the file's is asked for."""
    w = rig("air", f"world.object={data_file('jenga/jenga.urdf')}").world
    b = w.body_object
    inertia = np.sort(w.model.body_inertia[b])
    m, (L, W, H) = 0.05, (0.15, 0.05, 0.03)
    expect = np.sort([m * (W * W + H * H) / 12, m * (L * L + H * H) / 12, m * (L * L + W * W) / 12])
    assert inertia == pytest.approx(expect, rel=1e-3)
    w2 = rig("air", f"world.object={data_file('jenga/jenga.urdf')}",
             "world.object_inertia_from_file=true").world
    assert w2.model.body_inertia[w2.body_object] == pytest.approx([1.0, 1.0, 1.0])


def test_a_movable_joint_is_refused_naming_it(rig):
    with pytest.raises(ConfigError) as e:
        rig("air", f"world.object={data_file('TwoJointRobot_wo_fixedJoints.urdf')}")
    assert e.value.key == "world.object" and "must be rigid" in str(e.value)


def test_a_missing_or_broken_file_is_a_config_error(rig, tmp_path):
    with pytest.raises(ConfigError, match="no URDF file"):
        rig("air", f"world.object={tmp_path / 'none.urdf'}")
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot><link name='a'>")
    with pytest.raises(ConfigError) as e:
        rig("air", f"world.object={bad}")
    assert e.value.key == "world.object"
    (tmp_path / "nan.obj").write_text("v nan nan nan\n" * 4 + "f 1 2 3\nf 1 3 4\nf 1 2 4\n")
    broken = tmp_path / "broken.urdf"              # random_urdfs/168's mesh is such a file
    broken.write_text("<robot name='b'><link name='a'><inertial><mass value='0.1'/><inertia "
                      "ixx='1e-4' iyy='1e-4' izz='1e-4' ixy='0' ixz='0' iyz='0'/></inertial>"
                      "<collision><geometry><mesh filename='nan.obj'/></geometry></collision>"
                      "</link></robot>")
    with pytest.raises(ConfigError, match="vertices that are not numbers"):
        rig("air", f"world.object={broken}")


@pytest.mark.slow
def test_a_urdf_object_is_turned_in_both_scenarios(tacframe_manager):
    from tacframe.host import Host
    for scenario in ("air", "contact"):
        cfg = config.load(f"examples/mujoco-{scenario}.yaml", tacframe_manager.registry,
                          [f"world.object={data_file('jenga/jenga.urdf')}",
                           "world.object_length_mm=120", "world.object_mass_kg=0.1"],
                          task_params=TASK_PARAMS, phase_params=PHASE_PARAMS)
        res = Host(cfg, tacframe_manager, seed=1, quiet=True).run()
        assert res["outcome"] == "success", (scenario, res)


@pytest.mark.slow
def test_an_object_the_sensors_lose_while_the_pads_hold_it_is_not_reported_as_dropped(
        tacframe_manager):
    """Development object 189 at 119 mm and 45 g, in contact: the pads hold it (14.5 and 19.0 N
    in the engine) while one gel's face carries 1.19 N of the 20 N commanded. The drop check
    fires on what the sensors read; the phase ends as stopped, with both readings, not as
    dropped."""
    from tacframe.host import Host
    cfg = config.load("examples/mujoco-contact.yaml", tacframe_manager.registry,
                      [f"world.object={data_file('random_urdfs/189/189.urdf')}",
                       "world.object_length_mm=119.47647531440906",
                       "world.object_mass_kg=0.04516472726504835"],
                      task_params=TASK_PARAMS, phase_params=PHASE_PARAMS)
    res = Host(cfg, tacframe_manager, seed=1, quiet=True).run()
    assert res["outcome"] == "stopped" and res["failure_modes"] == ["ST"], res
    assert res["reason"].startswith("the tactile sensors lost the contact: tactile sensor"), res
    assert "the pads hold it" in res["reason"], res


def test_the_points_measured_are_those_on_the_hull():
    """A vertex inside a mesh's hull touches nothing and is not measured; a vertex on a hull's
    face is, as a corner is."""
    from tacframe_mujoco.urdf_object import hull_points
    corners = [[x, y, z] for x in (-0.02, 0.02) for y in (-0.01, 0.01) for z in (-0.005, 0.005)]
    on_face = [[0.0, 0.0, 0.005]]
    inside = [[0.0, 0.0, 0.0], [0.01, 0.002, -0.001]]
    spec = mujoco.MjSpec()
    spec.add_mesh(name="m").uservert = np.ravel(corners + on_face + inside).tolist()
    spec.worldbody.add_body(name="b").add_geom(type=mujoco.mjtGeom.mjGEOM_MESH, meshname="m")
    model = spec.compile()
    kept = hull_points(model, 0)
    assert len(kept) == 9 and model.mesh_vertnum[0] == 11
    # MuJoCo holds a mesh in its principal frame: the box's extents, in some order
    assert sorted(np.ptp(kept, axis=0)) == pytest.approx([0.01, 0.02, 0.04], abs=1e-6)
