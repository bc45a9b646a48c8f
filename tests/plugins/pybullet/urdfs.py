"""Small URDF and mesh files written for the tests: a box mesh as an OBJ, a URDF around links,
a link with an inertial, a collision shape and an optional friction."""
import textwrap


def box_obj(path, size_m):
    """A box mesh as an OBJ file: eight vertices, twelve triangles."""
    hx, hy, hz = (s / 2 for s in size_m)
    v = [(sx * hx, sy * hy, sz * hz) for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]
    faces = [(1, 2, 4), (1, 4, 3), (5, 7, 8), (5, 8, 6), (1, 5, 6), (1, 6, 2), (3, 4, 8),
             (3, 8, 7), (1, 3, 7), (1, 7, 5), (2, 6, 8), (2, 8, 4)]
    path.write_text("".join(f"v {a} {b} {c}\n" for a, b, c in v)
                    + "".join(f"f {a} {b} {c}\n" for a, b, c in faces))
    return path


def urdf(path, body: str):
    path.write_text(f"<robot name='t'>{textwrap.dedent(body)}</robot>")
    return str(path)


def link(name, geometry, xyz="0 0 0", rpy="0 0 0", mass=0.1, inertial_xyz="0 0 0",
          friction=None, inertia="0.001"):
    contact = (f"<contact><lateral_friction value='{friction}'/></contact>"
               if friction is not None else "")
    return f"""<link name='{name}'>{contact}
      <inertial><origin xyz='{inertial_xyz}'/><mass value='{mass}'/>
        <inertia ixx='{inertia}' ixy='0' ixz='0' iyy='{inertia}' iyz='0' izz='{inertia}'/>
      </inertial>
      <collision><origin xyz='{xyz}' rpy='{rpy}'/><geometry>{geometry}</geometry></collision>
    </link>"""


# A link with nothing in it, as a URDF's helper frames are (PyBullet warns of it on stdout).
HELPER_LINK = """<link name='mount'/>
    <joint name='m' type='fixed'><parent link='s'/><child link='mount'/>
      <origin xyz='0.3 0 0'/></joint>"""
