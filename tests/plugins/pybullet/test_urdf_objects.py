"""Objects as users bring them: URDFs measured from their own collision geometry over all links,
and grasped where ray tests find material (whole episodes on them: test_urdf_episodes.py)."""
import json

import numpy as np
import pybullet as pb
import pybullet_data
import pytest

from tacframe.errors import ConfigError
from tacframe.sim.facemap import MAP_PITCH_M
from tacframe.sim.hand import PAD_FRICTION, PAD_SPIN_M

from .urdfs import HELPER_LINK, box_obj, link, urdf

DATA = pybullet_data.getDataPath()


@pytest.fixture
def hammer(tmp_path):
    """Two links on a fixed joint: a 100 x 30 x 30 mm handle (60 g) and a 30 x 30 x 70 mm
    head (200 g) at its end, the head's mesh in a collision origin off its link's frame."""
    head = box_obj(tmp_path / "head.obj", (0.030, 0.030, 0.070))
    return urdf(tmp_path / "hammer.urdf", link("handle", "<box size='0.1 0.03 0.03'/>",
                                                   mass=0.06)
                 + link("head", f"<mesh filename='{head}'/>", xyz="0.01 0 0", mass=0.2,
                         inertial_xyz="0.01 0 0")
                 + """<joint name='j' type='fixed'><parent link='handle'/><child link='head'/>
                      <origin xyz='0.055 0 0'/></joint>""")


def test_size_centre_of_mass_and_axes_come_from_all_links(rig, hammer):
    w = rig("contact", f"world.object={hammer}").world
    g = w.obj.geometry
    # The whole hammer: 100 mm of handle + the 30 mm head beyond it (its centre at 65 mm).
    assert g.size_m * 1000 == pytest.approx([130.0, 30.0, 70.0], abs=0.5)
    assert g.mass_kg == pytest.approx(0.26)
    # The composite centre of mass: (0.06 * 0 + 0.2 * 0.065) / 0.26 = 50 mm from the handle's.
    assert g.com_B[0] * 1000 == pytest.approx(50.0, abs=0.5)
    pos, R_GK = w.object_pose()
    base, q = pb.getBasePositionAndOrientation(w.obj.body, physicsClientId=w.client)
    assert np.linalg.norm(pos - np.array(base)) * 1000 == pytest.approx(50.0, abs=0.5)


def test_a_rotated_mesh_is_measured_from_its_vertices_not_its_aabb(rig, tmp_path):
    mesh = box_obj(tmp_path / "box.obj", (0.087, 0.069, 0.073))
    path = urdf(tmp_path / "box.urdf", link("b", f"<mesh filename='{mesh}'/>", rpy="0.5 0.7 0.3"))
    w = rig("contact", f"world.object={path}").world
    assert w.obj.size_m * 1000 == pytest.approx([87.0, 69.0, 73.0], abs=0.5)
    lo, hi = pb.getAABB(w.obj.body, -1, physicsClientId=w.client)
    assert np.prod(np.array(hi) - np.array(lo)) > 1.5 * np.prod(w.obj.size_m)   # what it replaces


def test_placeholder_inertia_is_recomputed_unless_asked_and_mass_can_be_overridden(rig, tmp_path):
    path = urdf(tmp_path / "p.urdf", link("b", "<box size='0.12 0.03 0.05'/>", inertia="1"))
    w = rig("contact", f"world.object={path}").world
    mass, _, inertia = pb.getDynamicsInfo(w.obj.body, -1, physicsClientId=w.client)[:3]
    # From the box and its 100 g: m (b² + c²) / 12 about the long axis, not the file's 1 kg m².
    assert inertia[0] == pytest.approx(0.1 * (0.03 ** 2 + 0.05 ** 2) / 12, rel=1e-3)
    w2 = rig("contact", f"world.object={path}", "world.object_inertia_from_file=true").world
    assert pb.getDynamicsInfo(w2.obj.body, -1, physicsClientId=w2.client)[2][0] == pytest.approx(1.0)
    w3 = rig("contact", f"world.object={path}", "world.object_mass_kg=0.25").world
    mass3, _, inertia3 = pb.getDynamicsInfo(w3.obj.body, -1, physicsClientId=w3.client)[:3]
    assert mass3 == pytest.approx(0.25) and w3.obj.geometry.mass_kg == pytest.approx(0.25)
    assert inertia3[0] == pytest.approx(2.5 * inertia[0], rel=1e-6)


def test_pybullets_inertia_scaling_is_taken_out(rig, tmp_path):
    """random_urdfs' files ask PyBullet to triple each link's inertia, a stability aid for its
    solver: the object turns with its shape's inertia instead, as in MuJoCo."""
    plain = link("b", "<box size='0.12 0.03 0.05'/>")
    scaled = plain.replace("<inertial>", "<contact><inertia_scaling value='3.0'/></contact>"
                                         "<inertial>")
    inertia = []
    for name, body in (("plain", plain), ("scaled", scaled)):
        w = rig("air", f"world.object={urdf(tmp_path / f'{name}.urdf', body)}").world
        inertia.append(pb.getDynamicsInfo(w.obj.body, -1, physicsClientId=w.client)[2])
    assert inertia[1] == pytest.approx(inertia[0], rel=1e-12)
    assert inertia[0][0] == pytest.approx(0.1 * (0.03 ** 2 + 0.05 ** 2) / 12, rel=1e-3)


def test_length_scales_the_object_to_its_long_side(rig):
    w = rig("contact", f"world.object={DATA}/duck_vhacd.urdf", "world.object_length_mm=150").world
    assert w.obj.size_m[0] * 1000 == pytest.approx(150.0, abs=0.5)


def test_a_movable_joint_is_refused_with_its_name(rig, tmp_path):
    path = urdf(tmp_path / "hinge.urdf", link("a", "<box size='0.1 0.03 0.03'/>")
                 + link("b", "<box size='0.1 0.03 0.03'/>")
                 + """<joint name='hinge' type='revolute'><parent link='a'/><child link='b'/>
                      <origin xyz='0.1 0 0'/><axis xyz='0 1 0'/>
                      <limit lower='-1' upper='1' effort='1' velocity='1'/></joint>""")
    with pytest.raises(ConfigError, match="'hinge' is revolute; an object to reorient must be "
                                          "rigid") as err:
        rig("air", f"world.object={path}")
    assert err.value.key == "world.object"


def test_the_grasp_lands_on_material_of_a_two_link_object(rig, hammer):
    """K's +x points along the handle, the end farther from the centre of mass; in contact the
    requested centre, 25 % of the length from the centre of mass on that side, is on the handle:
    both pads hold it and it stays for a second."""
    r = rig("contact", f"world.object={hammer}")
    w = r.world
    plan = w.grasp_plan
    assert plan.fits and plan.moved_m < 0.003 and plan.width_m * 1000 == pytest.approx(30, abs=1)
    assert plan.centre_K[0] * 1000 == pytest.approx(0.25 * 130, abs=2.5)
    r.world.advance(1.0)
    assert r.get("gripper").state().force_n > 8.0


def test_where_the_requested_section_is_empty_the_nearest_good_one_is_taken(rig, tmp_path):
    """A dumbbell: two 30 mm cubes joined by a 1.5 mm wire. At the requested point, on the
    wire, material covers a few percent of the pad; the nearest section with material over a
    quarter of it is a cube's edge, 50 - 8 - 6 = 36 mm away (the pad's centre 6 mm past it)."""
    cube = "<box size='0.03 0.03 0.03'/>"
    joint = ("<joint name='{0}' type='fixed'><parent link='{1}'/><child link='{2}'/>"
             "<origin xyz='0.065 0 0'/></joint>")
    path = urdf(tmp_path / "db.urdf", link("a", cube)
                 + link("wire", "<box size='0.1 0.0015 0.0015'/>", mass=0.001) + link("b", cube)
                 + joint.format("j1", "a", "wire") + joint.format("j2", "wire", "b"))
    plan = rig("air", f"world.object={path}",          # air: the pads square with K's axes
               "world.grasp_offset_fraction=0.05").world.grasp_plan
    assert plan.fits and plan.coverage >= 0.25 and plan.width_m > 0.029
    assert plan.moved_m * 1000 == pytest.approx(36, abs=3)



def test_a_pinch_outside_the_friction_cone_is_moved_to_one_inside_it(rig):
    """The teddy at 83 mm and 353 g (an object bench draw): at the requested section the left
    pad's rim meets a face sloping 16° away while the right pad touches 12 mm along the long axis
    from it; the line between them lies 30° off the sloped face's normal, outside atan 0.5 = 27°,
    and the grip squeezed the teddy out within 0.2 s of letting go. The planner takes a section
    inside the cone, at this draw with the teddy laid out end for end (whose section's pivot axis
    tilts less), and both pads keep their load."""
    from tacframe_pybullet.drivers import pad_contacts
    r = rig("air", f"world.object={DATA}/teddy_vhacd.urdf", "world.object_length_mm=83.47",
            "world.object_mass_kg=0.353")
    w = r.world
    plan = w.grasp_plan
    assert plan.antipodal and plan.pinch_deg <= np.degrees(np.arctan(0.5))
    assert plan.end_deg == 180.0
    w.advance(1.0)
    for side in (0, 1):
        assert sum(cp[9] for cp in pad_contacts(w, side)) > 5.0


def test_a_mesh_object_starts_the_documented_gap_above_the_table(rig):
    """A convex mesh's collision margin (1 mm) lies outside its vertices: placed by its lowest
    vertex, random_urdfs/109 (91 mm, 224 g, a development draw) meets the table while the pads
    close, and the right pad wedges it against the table (412 N) clear of the left one. Placed
    by what touches, the narrow phase, it starts world.contact_depth_m above the table, and both
    pads hold it."""
    from tacframe_pybullet.drivers import pad_contacts
    r = rig("contact", f"world.object={DATA}/random_urdfs/109/109.urdf",
            "world.object_length_mm=90.66", "world.object_mass_kg=0.2238")
    w = r.world
    gap = min(cp[8] for cp in pb.getClosestPoints(w.obj.body, w.plane, 0.01,
                                                  physicsClientId=w.client))
    assert gap == pytest.approx(w.p["contact_depth_m"], abs=5e-5)
    w.advance(0.5)
    for side in (0, 1):
        assert sum(cp[9] for cp in pad_contacts(w, side)) > 5.0


def test_a_link_without_an_inertial_has_no_mass(rig, tmp_path):
    """By the URDF's rule; PyBullet's importer would give the helper link 1 kg 0.3 m away."""
    stick = link("s", "<box size='0.12 0.03 0.03'/>", mass=0.1)
    plain = rig("air", f"world.object={urdf(tmp_path / 'a.urdf', stick)}").world.obj.geometry
    mounted = rig("air", f"world.object={urdf(tmp_path / 'b.urdf', stick + HELPER_LINK)}"
                  ).world.obj.geometry
    assert mounted.mass_kg == pytest.approx(0.1, rel=1e-6)
    assert mounted.com_B == pytest.approx(plain.com_B, abs=1e-6)
    assert mounted.size_m == pytest.approx(plain.size_m)


def test_an_object_without_any_inertial_is_a_config_error(rig, tmp_path):
    path = urdf(tmp_path / "c.urdf", "<link name='s'><collision><geometry>"
                                      "<box size='0.12 0.03 0.03'/></geometry></collision></link>")
    with pytest.raises(ConfigError) as e:
        rig("air", f"world.object={path}")
    assert e.value.key == "world.object" and "no link has an <inertial>" in str(e.value)



def test_the_documented_mesh_urdf_is_measured_as_written(rig, tmp_path):
    """docs/simulation.md's six-line URDF around a CAD mesh in millimetres: a 120 x 30 x 40 mm
    box whose centre lies 20 mm along x from the mesh's origin, 150 g there."""
    doc = open("docs/simulation.md").read()
    (tmp_path / "part.urdf").write_text(doc.split("```xml\n")[1].split("```")[0])
    corners = np.array([(sx * 60.0 + 20.0, sy * 15.0, sz * 20.0)
                        for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    faces = [(0, 1, 3), (0, 3, 2), (4, 6, 7), (4, 7, 5), (0, 4, 5), (0, 5, 1), (2, 3, 7),
             (2, 7, 6), (0, 2, 6), (0, 6, 4), (1, 5, 7), (1, 7, 3)]
    record = np.dtype([("normal", "<f4", 3), ("corners", "<f4", (3, 3)), ("attr", "<u2")])
    triangles = np.zeros(len(faces), record)        # a binary STL: header, count, triangles
    triangles["corners"] = corners[np.array(faces)]
    (tmp_path / "part.stl").write_bytes(bytes(80) + np.uint32(len(faces)).tobytes()
                                        + triangles.tobytes())
    g = rig("air", f"world.object={tmp_path / 'part.urdf'}").world.obj.geometry
    assert g.mass_kg == pytest.approx(0.15)
    assert g.size_m == pytest.approx([0.12, 0.03, 0.04], abs=1e-6)
    centre = g.points_B.min(axis=0) + np.ptp(g.points_B, axis=0) / 2
    assert centre == pytest.approx(g.com_B, abs=1e-6)    # the inertial origin at the box's centre

def test_the_narrow_phase_map_agrees_with_the_ray_map(rig, hammer):
    """Where PyBullet's rays miss a compound mesh the planner maps the faces with a column in
    the narrow phase instead; on an object both see, the two maps agree to 0.3 mm."""
    from tacframe.sim.facemap import rays_agree
    from tacframe_pybullet import grasp
    from tacframe_pybullet.world import quat
    w = rig("air", f"world.object={hammer}").world
    g = w.obj.geometry
    pb.resetBasePositionAndOrientation(w.obj.body, [0, 0, 1.5], [0, 0, 0, 1],
                                       physicsClientId=w.client)
    com, R_GK = w.object_pose()
    pts = (g.points_B - g.com_B) @ g.axes_B
    xs, zs, y_plus, y_minus, hit = grasp._ray_map(w.client, w.obj.body, com, R_GK,
                                                  pts.min(axis=0), pts.max(axis=0))
    assert rays_agree(xs, zs, hit, pts) > 0.99
    xs, zs = xs[::4], zs[::4]                         # a coarser grid keeps the test short
    p_plus, p_minus, p_hit = grasp._probe_map(w.client, w.obj.body, com, R_GK, quat(R_GK), xs,
                                              zs, pts)
    both = hit[::4, ::4] & p_hit
    assert both.sum() > 0.9 * max(hit[::4, ::4].sum(), p_hit.sum())
    assert np.nanmax(np.abs(p_plus - y_plus[::4, ::4])[both]) < 5e-4
    assert np.nanmax(np.abs(p_minus - y_minus[::4, ::4])[both]) < 5e-4


def test_a_degenerate_mesh_is_a_clear_error(rig, tmp_path):
    """As random_urdfs/168 ships: PyBullet keeps no usable vertex of a mesh of NaNs."""
    mesh = tmp_path / "nan.obj"
    mesh.write_text("v nan nan nan\nv nan nan nan\nv nan nan nan\nf 1 2 3\n")
    path = urdf(tmp_path / "nan.urdf", link("b", f"<mesh filename='{mesh}'/>"))
    with pytest.raises(ConfigError, match="no extent to grasp .* a degenerate mesh"):
        rig("air", f"world.object={path}")


def test_in_contact_the_grasp_moves_until_the_table_pushes_far_enough_from_it(rig, tmp_path):
    """A squat 60 x 50 x 58 mm block tilted 45°, asked to be grasped 14 mm off its centre: its
    lowest corner would lie 10.6 mm from the grasp, inside r + s / μ = 8.6 + 3 mm, where the
    table's push slides it through the pads; the planner takes the nearest section beyond it.
    A slender 150 mm jenga block is pushed far from the grasp where asked."""
    path = urdf(tmp_path / "squat.urdf", link("b", "<box size='0.06 0.05 0.058'/>"))
    w = rig("contact", f"world.object={path}").world
    lever = -w.grasp_levers_m["table_x"]
    assert w.grasp_plan.moved_m > 0.0
    assert lever > w.grasp_plan.patch_radius_m + PAD_SPIN_M / PAD_FRICTION
    w = rig("contact", f"world.object={DATA}/jenga/jenga.urdf").world
    assert w.grasp_plan.fits and w.grasp_plan.moved_m < MAP_PITCH_M


def test_the_planned_grasp_keeps_the_table_levers(rig):
    """Beside the refusal, the planner keeps the levers it measured: a slender block tilted 45°
    rests on its far end's lower corner, on the hand's -x side, 0.64 as far out as it is deep
    (docs/results.md: below the table's μ, 0.6, a push straight down wedges)."""
    w = rig("contact", f"world.object={DATA}/jenga/jenga.urdf").world
    lv = w.grasp_levers_m
    assert lv["table_x"] < 0 and lv["table_depth"] > 0
    assert 0.6 < -lv["table_x"] / lv["table_depth"] < 0.7
    assert lv["gravity"] > 0


def test_the_world_says_where_the_planned_grasp_meets_the_table(rig):
    """PlansGrasp: the offset from the grasp centre to the lowest point, in the world, is the
    levers' (the hand starts with its axes along the world's); a built-in object, laid out from
    its model at a fixed grasp, has no planned one."""
    from tacframe.interfaces import PlansGrasp
    w = rig("contact", f"world.object={DATA}/jenga/jenga.urdf").world
    assert isinstance(w, PlansGrasp)
    off, lv = w.table_offset_m(), w.grasp_levers_m
    assert off[0] == pytest.approx(lv["table_x"]) and -off[2] == pytest.approx(lv["table_depth"])
    assert rig("contact", "world.object=glue_bottle").world.table_offset_m() is None


def test_probe_says_what_the_check_weighed_and_opens_nothing_on_a_refused_world(capsys):
    """`tacframe probe` on a user's object: the plan and its margins, and for an object the check
    refuses (the duck four times over, 219 N·mm of gravity against 167 N·mm of torsion at the
    grip's maximum) the refusal, the limit crossed, and no driver opened on a world that did
    not open."""
    from tacframe.cli import main
    duck = f"world.object={DATA}/duck_vhacd.urdf"
    assert main(["probe", "examples/sim-air.yaml", "--frames", "1", "--json", "--set", duck]) == 0
    report = json.loads(capsys.readouterr().out)
    m = report["grasp"]["margins"]
    assert m["torsion_at_min_nmm"] < m["gravity_torque_nmm"] < m["torsion_at_max_nmm"]
    assert main(["probe", "examples/sim-air.yaml", "--frames", "1", "--set", duck,
                 "--set", "world.object_scale=4"]) == 3
    out = capsys.readouterr().out
    assert "refused, too heavy for its lever" in out
    assert out.count("not opened: the world did not open") == 5      # gripper to tactile
    assert "AttributeError" not in out
    limits = next(x for x in out.splitlines() if x.startswith("limits: "))
    assert "gravity's torque about the grasp 219" in limits
