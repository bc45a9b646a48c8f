"""Whole episodes on objects as users bring them: refused with the physics when a pivot cannot
work, a failed grasp aborted before the method runs, an object turning as it is let go gripped
until it stops, a dropped object reported as dropped, and success held at the target."""
import json
import subprocess
import sys

import pybullet_data
import pytest

from .urdfs import HELPER_LINK, link, urdf

DATA = pybullet_data.getDataPath()


def _run(tmp_path, scenario, *sets):
    args = [sys.executable, "-m", "tacframe", "run", f"examples/sim-{scenario}.yaml", "--json"]
    for s in sets:
        args += ["--set", s]
    proc = subprocess.run(args, capture_output=True, text=True, timeout=300)
    def strict(constant):                      # NaN and Infinity are not JSON
        raise ValueError(f"{constant} in the JSON output")
    return proc.returncode, json.loads(proc.stdout, parse_constant=strict), proc.stderr


@pytest.mark.slow
@pytest.mark.parametrize("sets, why", [
    (("world.object={DATA}/jenga/jenga.urdf", "world.object_scale=5"), "too wide"),
    (("world.object={DATA}/jenga/jenga.urdf", "world.object_mass_kg=3.0"), "too heavy"),
    # Grasped through its centre of mass: no lever for gravity to turn it by.
    (("world.object={DATA}/lego/lego.urdf", "world.grasp_offset_fraction=0"),
     "a lever too short: gravity's torque"),
    # 53 mm from its centre of mass: 207 N·mm of gravity against the torsion its pinches leave,
    # so it turns as soon as it is let go; no section holds it (at 100 g one across the long
    # axis does: test_the_air_moves_across_...).
    (("world.object={DATA}/duck_vhacd.urdf", "world.object_length_mm=210.56",
      "world.object_mass_kg=0.4"), "too heavy for its lever"),
])
def test_an_object_outside_a_pivot_is_refused_with_the_physics(tmp_path, sets, why):
    code, res, err = _run(tmp_path, "air", *(s.format(DATA=DATA) for s in sets))
    assert code == 2 and res["outcome"] == "refused", res
    assert why in res["reason"] and "world.object" in res["reason"]
    assert res["held"] is False
    assert res["grasp"]["width_mm"] > 0.0          # the section the refusal was judged on
    m = res["grasp"]["margins"]                    # and the record shows the limit it crosses
    crossed = {"too wide": True, "too heavy": m["weight_n"] > m["friction_hold_n"],
               "a lever too short: gravity's torque":
                   m["gravity_torque_nmm"] <= m["torsion_at_min_nmm"],
               "too heavy for its lever": m["gravity_torque_nmm"] > m["torsion_at_max_nmm"]}
    assert crossed[why], m


def test_the_air_moves_across_the_long_axis_to_a_section_the_check_passes(rig):
    """The duck at 210 mm and 100 g, across its narrowest direction: 53 mm from its centre of
    mass, the planner moves across the long axis, at the same place along it (gravity's lever),
    to a section whose pivot axis is on the closing axis and that the check passes."""
    from tacframe.sim.grasp import MAX_AXIS_TILT_DEG, SECTION_SHIFT_M
    w = rig("air", f"world.object={DATA}/duck_vhacd.urdf", "world.object_length_mm=210.56",
            "world.object_mass_kg=0.1", "world.grasp_rolls=1").world
    plan = w.grasp_plan
    assert plan.antipodal and plan.axis_tilt_deg <= MAX_AXIS_TILT_DEG
    assert plan.patch_radius_m * 1000 == pytest.approx(1.5, abs=0.1)   # off the rims' points
    assert plan.moved_m < 1e-4 and 0.01 < -plan.centre_K[2] <= SECTION_SHIFT_M + 0.005
    assert w.grasp_levers_m["gravity"] * 1000 == pytest.approx(52.7, abs=0.1)


SLIPPERY_GRASP = "world.grasp_offset_fraction=0.08"


@pytest.fixture
def slippery(tmp_path):
    """A 100 g stick with μ = 0.05 on the pads: held above F = m g / (2 μ) = 9.8 N only. Its
    torsional friction is as small (24 N·mm at 20 N): it is pinched 10 mm from its centre of
    mass (``SLIPPERY_GRASP``) so that 20 N still holds gravity's torque, 9.6 N·mm."""
    return urdf(tmp_path / "slip.urdf", link("s", "<box size='0.12 0.025 0.025'/>",
                                               friction=0.05))


@pytest.mark.slow
def test_an_object_the_grip_cannot_hold_aborts_as_grasp_failed(tmp_path, slippery):
    code, res, err = _run(tmp_path, "air", f"world.object={slippery}", SLIPPERY_GRASP,
                          "task.grip_force_n=5")
    assert code == 3 and res["outcome"] == "aborted", res
    assert res["reason"].startswith("grasp failed:") and "carries" in res["reason"]
    # and the simulation says why: m g = 0.98 N against 2 μ F = 2 × 0.05 × 5 N
    assert "its weight, 0.98 N, exceeds what two pads hold by friction at 5 N" in res["reason"]
    # and what the pose source saw of it as it was let go, as the record's settle has it
    seen = (f"the pose source saw it turn {res['settle']['turned_deg']:.1f}° as it was let go, "
            f"at up to {res['settle']['max_rate_deg_s']:.0f}°/s")
    assert res["reason"].endswith(f"; {seen}"), res["reason"]
    assert res["cycles"] == 0                  # the method never ran
    assert res["final_error_deg"] is None      # nor measured an error


@pytest.fixture
def lever(tmp_path):
    """A 150 g stick, 140 mm long, pinched 50 mm from its centre of mass (``LEVER_GRASP``):
    gravity's torque about the grasp, 74 N·mm, exceeds the pads' torsion (12 N·mm per N of
    grip, by the feasibility check) below about 6 N."""
    return urdf(tmp_path / "lever.urdf", link("s", "<box size='0.14 0.025 0.025'/>",
                                                mass=0.15, inertia="0.0002"))


LEVER_GRASP = "world.grasp_offset_fraction=0.35"


@pytest.mark.slow
def test_an_object_turning_as_it_is_let_go_is_gripped_until_it_stops(tmp_path, lever):
    """At the phase's 3 N the stick swings in the pads as the grasp settles; the host raises the
    grip until it stops and the method starts from that force. Without it, it swings down."""
    code, res, err = _run(tmp_path, "air", f"world.object={lever}", LEVER_GRASP,
                          "task.grip_force_n=3")
    free_code, free, free_err = _run(tmp_path, "air", f"world.object={lever}", LEVER_GRASP,
                              "task.grip_force_n=3", "host.settle_max_rate_deg_s=null")
    assert free["settle"]["force_n"] == 3.0 and free["settle"]["max_rate_deg_s"] > 100.0
    assert 3.0 < res["settle"]["force_n"] <= 20.0, res["settle"]
    assert res["settle"]["turned_deg"] < 0.5 * free["settle"]["turned_deg"], (res, free)
    assert code == 0 and res["outcome"] == "success", res
    assert free_code == 1 and free["outcome"] != "success", free
    assert "the grip rose from 3.00 to" in err and "settling:" not in free_err


@pytest.mark.slow
def test_a_dropped_object_is_reported_as_dropped(tmp_path, slippery):
    """Held at 15 N, the air task-oriented action lowers the grip until it slides out, well
    before it could turn to a 90° target."""
    code, res, err = _run(tmp_path, "air", f"world.object={slippery}", SLIPPERY_GRASP,
                          "task.grip_force_n=15", "task.target_deg=90",
                          "world.grasp_force_n=15")
    assert code == 1 and res["outcome"] == "slipped", res
    assert res["reason"].startswith("dropped:"), res["reason"]
    assert "SL" in res["failure_modes"] and res["held"] is False


@pytest.mark.slow
def test_success_is_held_at_the_target_or_reported_as_not_held(tmp_path):
    code, res, _ = _run(tmp_path, "air", "world.object=stapler")
    assert code == 0 and res["held"] is True and res["phases"][0]["held"] is True
    assert res["phases"][0]["hold_max_error_deg"] < 5.0
    assert res["phases"][0]["hold_max_rate_deg_s"] < 5.0
    # Held at the grip's minimum after the stop, the stapler keeps turning out of the window.
    code, res, _ = _run(tmp_path, "air", "world.object=stapler", "task.hold_force_n=0.5")
    assert code == 0 and res["outcome"] == "success" and res["held"] is False
    assert "left the target" in res["phases"][0]["held_reason"] or \
        "still turning" in res["phases"][0]["held_reason"]


@pytest.mark.slow
def test_stdout_carries_one_json_object_while_pybullet_warns(tmp_path):
    """PyBullet's importer prints its warning about the helper link on stdout, from C."""
    path = urdf(tmp_path / "d.urdf", link("s", "<box size='0.12 0.03 0.03'/>") + HELPER_LINK)
    code, res, err = _run(tmp_path, "air", f"world.object={path}")
    assert res["outcome"] == "success" and code == 0, res
    assert "No inertial data" in err
