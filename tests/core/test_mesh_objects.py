"""A bare mesh file as ``world.object``: read (OBJ, binary and ASCII STL), checked to bound a
solid, and wrapped as a one-link URDF at its centre of mass (tacframe.sim.mesh.mesh_urdf)."""
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from tacframe.errors import ConfigError
from tacframe.sim.mesh import _stl_pieces, mesh_urdf, stl_is_binary

from ..meshes import write_obj, write_stl


def _inertial(urdf: str):
    link = ET.parse(urdf).getroot().find("link")
    xyz = np.array(link.find("inertial/origin").get("xyz").split(), dtype=float)
    return xyz, float(link.find("inertial/mass").get("value")), link


@pytest.mark.parametrize("kind", ["obj", "stl", "ascii.stl"])
def test_a_mesh_is_wrapped_at_the_centre_of_mass_of_its_solid(tmp_path, kind):
    mesh = tmp_path / f"box.{kind}"
    size, centre = (0.14, 0.03, 0.05), (0.01, -0.002, 0.003)
    if kind == "obj":
        write_obj(mesh, [(size, centre)])
    else:
        write_stl(mesh, size, centre, binary=kind == "stl")
    out = tmp_path / "out"
    out.mkdir()
    urdf = mesh_urdf(str(mesh), 0.12, out)
    com, mass, link = _inertial(urdf)
    assert com == pytest.approx(centre, abs=1e-7) and mass == 0.12
    # The engines read binary STL only: an ASCII one is written beside the URDF as binary.
    loaded = out / "box_ascii.stl" if kind == "ascii.stl" else mesh.resolve()
    for part in ("visual", "collision"):
        assert link.find(f"{part}/geometry/mesh").get("filename") == str(loaded)
    if kind == "ascii.stl":
        assert stl_is_binary(loaded) and not stl_is_binary(mesh)
        assert _stl_pieces(loaded)[0] == pytest.approx(_stl_pieces(mesh)[0], abs=1e-8)


def test_the_pieces_of_a_decomposed_mesh_weigh_by_their_volumes(tmp_path):
    """Two boxes touching face to face, as two objects of one OBJ file: each piece is closed
    (their shared face does not make an edge border three faces), and the centre of mass lies
    nearer the bigger one."""
    mesh = tmp_path / "two.obj"
    big, small = ((0.06, 0.03, 0.03), (0.0, 0.0, 0.0)), ((0.02, 0.03, 0.03), (0.04, 0.0, 0.0))
    write_obj(mesh, [big, small])
    com, _, _ = _inertial(mesh_urdf(str(mesh), 0.1, tmp_path))
    assert com == pytest.approx([(3 * 0.0 + 1 * 0.04) / 4, 0.0, 0.0], abs=1e-9)


def test_a_mesh_without_a_mass_an_open_one_or_none_is_a_config_error(tmp_path):
    mesh = tmp_path / "box.obj"
    write_obj(mesh, [((0.1, 0.03, 0.05), (0, 0, 0))])
    with pytest.raises(ConfigError, match="a mesh carries no mass") as err:
        mesh_urdf(str(mesh), None, tmp_path)
    assert err.value.key == "world.object_mass_kg"
    with pytest.raises(ConfigError, match="no mesh file") as err:
        mesh_urdf(str(tmp_path / "nothing.stl"), 0.1, tmp_path)
    assert err.value.key == "world.object"
    write_obj(mesh, [((0.1, 0.03, 0.05), (0, 0, 0))], drop_face=True)
    with pytest.raises(ConfigError, match=r"do not bound a solid \(4 edges border one face") \
            as err:
        mesh_urdf(str(mesh), 0.1, tmp_path)
    assert err.value.key == "world.object"
    mesh.write_text("v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nf 1 2 3\nf 1 3 2\n")   # closed, and flat
    with pytest.raises(ConfigError, match="enclose no volume: a flat or degenerate surface"):
        mesh_urdf(str(mesh), 0.1, tmp_path)
    mesh.write_text("v 0 0 0\nv 1 0 0\n")
    with pytest.raises(ConfigError, match="no faces"):
        mesh_urdf(str(mesh), 0.1, tmp_path)
