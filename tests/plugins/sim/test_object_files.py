"""A user's own object files in every engine: a bare mesh grasped, a mesh in the wrong unit, a
file from the home folder, and what `tacframe check` catches before any engine opens a file
(tacframe.sim.shape.check_urdf and each world's own check)."""
import subprocess
import sys
from pathlib import Path

import pytest

from ...meshes import write_obj, write_stl
from .conftest import example


@pytest.mark.parametrize("kind", ["obj", "stl", "ascii.stl"])
def test_a_bare_mesh_file_is_an_object_grasped_across_its_width(rig, tmp_path, kind):
    """A box 140 x 30 x 50 mm as a mesh file alone, with its mass: both pads hold it across its
    30 mm, and the run's record has it as measured; the URDF written for it is gone once the
    world closes. An ASCII STL, which neither engine reads, too."""
    mesh = tmp_path / f"box.{kind}"
    if kind == "obj":
        write_obj(mesh, [((0.14, 0.03, 0.05), (0.01, 0.0, 0.0))])
    else:
        write_stl(mesh, (0.14, 0.03, 0.05), (0.01, 0.0, 0.0), binary=kind == "stl")
    r = rig("air", f"world.object={mesh}", "world.object_mass_kg=0.1")
    w = r.world
    w.advance(0.5)
    assert [w.pad_normal_force(side) for side in (0, 1)] == pytest.approx([10.0, 10.0], rel=0.05)
    assert 28.0 < r.get("gripper").state().opening_mm < 33.0
    report = w.grasp_report()
    assert report["object"] == {"mass_kg": 0.1, "size_mm": [140.0, 30.0, 50.0],
                                "collision_points": 8}       # the box's corners
    assert report["margins"]["weight_n"] == pytest.approx(0.981)
    folder = w._files.name
    r.close()
    assert not Path(folder).exists()


def test_a_mesh_drawn_in_millimetres_is_an_error_that_names_the_scale(rig, tmp_path):
    """A 120 mm part whose mesh is in millimetres reads as 120 m: an error naming world.object
    and the scale that reads it right, raised before the grasp's ray map (which for 120 m would
    take tens of GiB); with the scale, or a long side asked for, it is grasped."""
    from tacframe.errors import ConfigError
    write_obj(tmp_path / "part.obj", [((120.0, 35.0, 50.0), (0.0, 0.0, 0.0))])
    with pytest.raises(ConfigError) as err:
        rig("air", f"world.object={tmp_path}/part.obj", "world.object_mass_kg=0.1")
    assert err.value.key == "world.object"
    assert f"world.object: {tmp_path}/part.obj: the object is 120000 x " in str(err.value)
    assert "world.object_scale=0.001" in str(err.value)
    for size in ("world.object_scale=0.001", "world.object_length_mm=120"):
        r = rig("air", f"world.object={tmp_path}/part.obj", "world.object_mass_kg=0.1", size)
        assert r.world.grasp_object["size_mm"][0] == pytest.approx(120.0, abs=0.5)


def test_a_file_object_and_an_obstacle_may_be_given_from_the_home_folder(rig, tmp_path,
                                                                        monkeypatch):
    monkeypatch.setenv("HOME", str(tmp_path))
    write_obj(tmp_path / "box.obj", [((0.14, 0.03, 0.05), (0.0, 0.0, 0.0))])
    (tmp_path / "block.urdf").write_text(
        "<robot name='block'><link name='base'><collision><geometry><box size='0.05 0.05 0.05'/>"
        "</geometry></collision></link></robot>")
    r = rig("air", "world.object=~/box.obj", "world.object_mass_kg=0.1",
            "world.obstacles=[{shape: urdf, path: ~/block.urdf, position_m: [0.3, 0.3, 0.0]}]")
    r.world.advance(0.3)
    assert [r.world.pad_normal_force(side) for side in (0, 1)] == pytest.approx([10.0, 10.0],
                                                                               rel=0.05)


@pytest.mark.parametrize("overrides, message", [
    (["object={tmp}/none.urdf"], "world.object: no URDF file at {tmp}/none.urdf"),
    (["object={tmp}/none.stl"], "world.object: no mesh file at {tmp}/none.stl"),
    (["object=glue_botle"], "world.object: 'glue_botle' is neither a built-in object nor a "
                            ".urdf, .obj or .stl path (did you mean 'glue_bottle'?)"),
    (["object={tmp}/box.obj"],
     "world.object_mass_kg: {tmp}/box.obj: a mesh carries no mass; set world.object_mass_kg"),
    (["object={tmp}/box.obj", "object_mass_kg=0.1", "object_mass_scale=2"],
     "world.object_mass_scale: object_mass_scale applies to the built-in objects only"),
    (["object={tmp}/hinge.urdf"], "world.object: {tmp}/hinge.urdf: joint 'j' is revolute; an "
                                  "object to reorient must be rigid (fixed joints only)"),
    (["object={tmp}/soft.urdf"], "world.object: {tmp}/soft.urdf: <deformable> 'torus' is a soft "
                                 "body (PyBullet's URDF extension); an object to reorient must be "
                                 "rigid"),
    (["object={tmp}/ghost.urdf"], "world.object: {tmp}/ghost.urdf: the object has no collision "
                                  "geometry to grasp"),
    (["object={tmp}/gone.urdf"], "world.object: {tmp}/gone.urdf: no mesh file at link 'a': "
                                 "gone.obj"),
    (["object={tmp}/cut.urdf"], "world.object: {tmp}/cut.urdf: not a URDF file: "),
    (["object={tmp}/massless.urdf"], "world.object: {tmp}/massless.urdf: no link has an "
                                     "<inertial>"),
    (["object={tmp}/static.urdf", "object_mass_kg=0.1"],
     "world.object: {tmp}/static.urdf: every link's mass is 0, which marks a static body"),
    (["object={tmp}/negative.urdf"], "world.object: {tmp}/negative.urdf: link 'a' has a "
                                      "negative mass"),
    (["object={tmp}/typo.urdf"], "world.object: {tmp}/typo.urdf: link 'a': mass '0,1' is not a "
                                 "number"),
    (["object={tmp}/ascii.urdf"], "world.object: {tmp}/ascii.urdf: link 'a': box.stl is an "
                                  "ASCII STL, which neither engine reads"),
    (["object={tmp}/ply.urdf"], "world.object: {tmp}/ply.urdf: link 'a': box.ply is a .ply "
                                "file, a mesh format neither engine reads"),
])
def test_tacframe_check_catches_an_object_it_cannot_build(engine, tmp_path, overrides, message):
    write_obj(tmp_path / "box.obj", [((0.1, 0.03, 0.05), (0, 0, 0))])
    inertial = ("<inertial><mass value='0.1'/><inertia ixx='1e-4' iyy='1e-4' izz='1e-4' ixy='0' "
                "ixz='0' iyz='0'/></inertial>")
    box = "<collision><geometry><box size='0.1 0.03 0.03'/></geometry></collision>"

    def mesh(file):
        return f"<collision><geometry><mesh filename='{file}'/></geometry></collision>"
    for name, body in [
            ("hinge", f"<link name='a'>{inertial}{box}</link><link name='b'>{inertial}{box}</link>"
                      "<joint name='j' type='revolute'><parent link='a'/><child link='b'/>"
                      "<limit lower='-1' upper='1' effort='1' velocity='1'/></joint>"),
            ("soft", "<deformable name='torus'><inertial><mass value='3'/></inertial>"
                     "<visual filename='torus.vtk'/></deformable>"),
            ("ghost", f"<link name='a'>{inertial}<visual><geometry><box size='0.1 0.03 0.03'/>"
                      "</geometry></visual></link>"),
            ("gone", f"<link name='a'>{inertial}<collision><geometry><mesh filename='gone.obj'/>"
                     "</geometry></collision></link>"),
            ("massless", f"<link name='a'>{box}</link>"),
            ("static", f"<link name='a'>{inertial.replace('0.1', '0')}{box}</link>"),
            ("negative", f"<link name='a'>{inertial.replace('0.1', '-0.1')}{box}</link>"),
            ("typo", f"<link name='a'>{inertial.replace('0.1', '0,1')}{box}</link>"),
            ("ascii", f"<link name='a'>{inertial}{mesh('box.stl')}</link>"),
            ("ply", f"<link name='a'>{inertial}{mesh('box.ply')}</link>")]:
        (tmp_path / f"{name}.urdf").write_text(f"<robot name='{name}'>{body}</robot>")
    write_stl(tmp_path / "box.stl", (0.1, 0.03, 0.05), (0, 0, 0), binary=False)
    (tmp_path / "box.ply").write_text("ply\nformat ascii 1.0\nend_header\n")
    (tmp_path / "cut.urdf").write_text("<robot name='cut'><link name='a'")
    sets = [a for o in overrides for a in ("--set", "world." + o.format(tmp=tmp_path))]
    r = subprocess.run([sys.executable, "-m", "tacframe", "check", example(engine, "air"), *sets],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and message.format(tmp=tmp_path) in r.stderr, r.stderr


def test_a_collada_mesh_is_read_by_pybullet_and_refused_by_mujocos_check(engine, tmp_path):
    """PyBullet reads a Collada (.dae) collision mesh, MuJoCo does not: its world's check says
    so with the config, naming the link and the file."""
    duck = Path(pytest.importorskip("pybullet_data", reason="needs the sim extra").getDataPath(),
                "duck.dae")
    (tmp_path / "duck.urdf").write_text(
        f"<robot name='duck'><link name='a'><inertial><mass value='0.1'/><inertia ixx='1e-4' "
        f"iyy='1e-4' izz='1e-4' ixy='0' ixz='0' iyz='0'/></inertial><collision><geometry>"
        f"<mesh filename='{duck}'/></geometry></collision></link></robot>")
    r = subprocess.run([sys.executable, "-m", "tacframe", "check", example(engine, "air"), "--set",
                        f"world.object={tmp_path}/duck.urdf"], capture_output=True, text=True,
                       timeout=60)
    if engine == "pybullet":
        assert r.returncode == 0, r.stderr
    else:
        assert r.returncode == 2 and (f"world.object: {tmp_path}/duck.urdf: link 'a': {duck} is "
                                      f"a Collada mesh, which MuJoCo does not read") in r.stderr, \
            r.stderr


def test_a_urdf_with_a_binary_stl_mesh_passes_check_and_is_grasped(rig, engine, tmp_path):
    """The engines read a binary STL, so the check that refuses an ASCII one passes it."""
    write_stl(tmp_path / "box.stl", (0.12, 0.03, 0.05), (0, 0, 0))
    (tmp_path / "part.urdf").write_text(
        "<robot name='part'><link name='a'><inertial><mass value='0.1'/><inertia ixx='1e-4' "
        "iyy='1e-4' izz='1e-4' ixy='0' ixz='0' iyz='0'/></inertial><collision><geometry>"
        "<mesh filename='box.stl'/></geometry></collision></link></robot>")
    r = subprocess.run([sys.executable, "-m", "tacframe", "check", example(engine, "air"), "--set",
                        f"world.object={tmp_path}/part.urdf"], capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 0, r.stderr
    w = rig("air", f"world.object={tmp_path}/part.urdf").world
    assert w.grasp_object["size_mm"] == pytest.approx([120.0, 30.0, 50.0], abs=0.5)
