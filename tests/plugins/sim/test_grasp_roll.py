"""The closing direction rolled about the object's long axis: where the pads, closing across the
object's narrowest direction, meet faces whose pivot axis tilts, the planner closes across
another direction at the same place along the long axis, where it does not."""
import math
from pathlib import Path

import pytest

from tacframe.sim.grasp import MAX_AXIS_TILT_DEG
from tacframe.sim.rolls import ROLL_SAME_PLACE_M


def _box(name, size, mass):
    return f"""<link name='{name}'>
      <inertial><mass value='{mass}'/><inertia ixx='1e-5' ixy='0' ixz='0' iyy='1e-5' iyz='0'
        izz='1e-5'/></inertial>
      <collision><geometry><box size='{size}'/></geometry></collision></link>"""


def _fixed(child, xyz):
    return (f"<joint name='{child}' type='fixed'><parent link='slab'/><child link='{child}'/>"
            f"<origin xyz='{xyz}'/></joint>")


@pytest.fixture
def stepped(tmp_path):
    """A slab 150 x 20 x 80 mm with a 3 mm rib along each of its broad faces, the one on +y
    over z from -4 to 35 mm and the one on -y from -35 to 4: closed across y (its narrowest,
    26 mm), the pads bear on the two ribs, offset in z, so the line between them tilts off the
    closing axis wherever a pad lies; closed across z (80 mm), on two flat parallel ends."""
    path = tmp_path / "stepped.urdf"
    path.write_text("<robot name='stepped'>"
                    + _box("slab", "0.15 0.02 0.08", 0.10)
                    + _box("up", "0.15 0.003 0.039", 0.02)
                    + _box("down", "0.15 0.003 0.039", 0.02)
                    + _fixed("up", "0 0.0115 0.0155") + _fixed("down", "0 -0.0115 -0.0155")
                    + "</robot>")
    return str(path)


@pytest.mark.parametrize("scenario", ["air", "contact"])
def test_a_tilted_pivot_axis_is_avoided_by_closing_across_another_direction(rig, stepped,
                                                                            scenario):
    narrowest = rig(scenario, f"world.object={stepped}", "world.grasp_rolls=1").world.grasp_plan
    assert narrowest.roll_deg == 0.0
    assert narrowest.axis_tilt_deg > 3.0 and narrowest.width_m < 0.03
    rolled = rig(scenario, f"world.object={stepped}", "world.grasp_rolls=6").world.grasp_plan
    assert rolled.roll_deg == 90.0
    assert rolled.axis_tilt_deg <= MAX_AXIS_TILT_DEG
    assert rolled.width_m == pytest.approx(0.080, abs=0.002)      # across the flat ends
    if scenario == "air":         # the same place along the long axis: the same lever
        assert abs(rolled.centre_K[0] - narrowest.centre_K[0]) <= ROLL_SAME_PLACE_M


def test_a_straight_pivot_axis_across_the_narrowest_direction_is_kept(rig, tmp_path):
    box = tmp_path / "box.urdf"
    box.write_text("<robot name='box'>" + _box("slab", "0.15 0.03 0.06", 0.1) + "</robot>")
    plan = rig("air", f"world.object={box}").world.grasp_plan
    assert plan.roll_deg == 0.0 and plan.axis_tilt_deg <= MAX_AXIS_TILT_DEG
    assert plan.width_m == pytest.approx(0.030, abs=0.001)


@pytest.fixture
def half_stepped(tmp_path):
    """The stepped slab's ribs over its -x half only (x from -75 to 0 mm): the air's grasp, a
    quarter of the length on the -x side of the centre of mass, bears on the offset ribs; laid
    out end for end, it pinches the bare slab's flat faces at the same distance from the centre
    of mass."""
    path = tmp_path / "half_stepped.urdf"
    path.write_text("<robot name='half_stepped'>"
                    + _box("slab", "0.15 0.02 0.08", 0.10)
                    + _box("up", "0.075 0.003 0.039", 0.01)
                    + _box("down", "0.075 0.003 0.039", 0.01)
                    + _fixed("up", "-0.0375 0.0115 0.0155")
                    + _fixed("down", "-0.0375 -0.0115 -0.0155")
                    + "</robot>")
    return str(path)


def test_the_air_grasps_the_other_end_where_its_section_is_straight(rig, half_stepped):
    """Closing across the narrowest direction only (one roll), the section a quarter of the
    length from the centre of mass tilts where the ribs are; the air lays the object out end for
    end and takes the straight section on the bare half, at the same distance from the centre
    of mass. Contact keeps the first way."""
    plan = rig("air", f"world.object={half_stepped}", "world.grasp_rolls=1").world.grasp_plan
    assert plan.end_deg == 180.0 and plan.straight
    assert plan.width_m == pytest.approx(0.020, abs=0.002)          # the bare slab
    contact = rig("contact", f"world.object={half_stepped}",
                  "world.grasp_rolls=1").world.grasp_plan
    assert contact.end_deg == 0.0


def test_contact_lays_an_object_out_steeper_where_no_section_keeps_the_tables_lever(rig):
    """Development object 428 (drawn to 67 mm and 312 g, as the object bench draws it): laid out
    at contact's 45°, no straight section keeps the table's lever through the turn, either way
    round; from 70° one does. The object starts with its long axis tilted so, and the plan is the
    one contact makes when asked for 70° outright."""
    path = Path(pytest.importorskip("pybullet_data", reason="needs the sim extra").getDataPath(),
                "random_urdfs/428/428.urdf")
    obj = (f"world.object={path}", "world.object_length_mm=67.36",
           "world.object_mass_kg=0.3115")
    w = rig("contact", *obj).world
    plan = w.grasp_plan
    assert plan.start_tilt_deg == 70.0 and plan.straight and not plan.lands
    assert w.grasp_report()["start_tilt_deg"] == 70.0
    _, R_GK = w.object_pose()
    assert math.degrees(math.asin(abs(R_GK[2, 0]))) == pytest.approx(70.0, abs=1.0)
    asked = rig("contact", *obj, "world.contact_tilt_deg=70").world.grasp_plan
    assert asked.start_tilt_deg is None and not asked.lands
    assert asked.centre_K == pytest.approx(plan.centre_K, abs=1e-6)
