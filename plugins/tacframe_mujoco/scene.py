"""The scene as a MuJoCo model (MjSpec): a table, the hand, the object and the obstacles.

- **The hand** is a free body welded to a mocap target (the floating arm moves the target; the
  weld's time constant is ``arm_time_constant_s``), carrying two pads on prismatic joints along
  ±y_H, coupled by a joint equality (a parallel gripper's linkage) and pushed by force actuators.
- **Contacts of the object** are explicit pairs, so that each pair's friction is the product of
  the two surfaces' coefficients, as in PyBullet (MuJoCo would otherwise take the larger one):
  pad-object pairs have condim 4, sliding μ_pad μ_obj and torsion PAD_SPIN_M μ_obj (the gel
  patch's, tacframe.sim.hand); table-object and obstacle-object pairs condim 3. Nothing else
  collides.
- **A compliant object** (the board eraser) gets its contact stiffness and damping directly, at
  a constant impedance, so that each contact point's force per metre is the spec's, as Bullet
  applies it (``compliant_solref``).
- **Inertia** of a built-in object: a uniform box over its bounding box at the model's centre of
  mass, as Bullet computes it for a convex hull or compound.
- **The glue stick's texture**: MuJoCo's contact frame does not follow the object, so friction
  cannot be lower along the stick alone; its sliding friction is the along-the-stick value in
  every direction, its torsion the across value (docs/simulation.md).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from tacframe.geometry import quaternion_xyzw
from tacframe.sim import objects as sim_objects
from tacframe.sim.hand import (HAND_START_M, LEFT, PAD_FRICTION, PAD_HALF_M, PAD_MASS_KG,
                               PAD_SPIN_M, PALM_MASS_KG, RIGHT, SIGN)

PAD_NAMES = {LEFT: "pad_left", RIGHT: "pad_right"}
OBJECT = "object"
TABLE = "table"
COUPLING_TIME_CONSTANT_S = 0.002     # the finger linkage's equality
OBJECT_GROUP = 2                     # the object's geoms, alone in their group, for rays
OBJECT_GROUP_MASK = np.array([0, 0, 1, 0, 0, 0], dtype=np.uint8)
CONES = {"elliptic": mujoco.mjtCone.mjCONE_ELLIPTIC, "pyramidal": mujoco.mjtCone.mjCONE_PYRAMIDAL}


def wxyz(R: np.ndarray) -> list[float]:
    """Rotation matrix -> MuJoCo's quaternion [w, x, y, z]."""
    x, y, z, w = quaternion_xyzw(R)
    return [w, x, y, z]


@dataclass
class Built:
    """What the world needs to find in the compiled model."""

    spec: mujoco.MjSpec
    object_geoms: list[str] = field(default_factory=list)
    obstacle_geoms: list[str] = field(default_factory=list)


def new_spec(p: dict) -> mujoco.MjSpec:
    """The options: time step, friction cone, impratio, solver iterations and tolerance
    (docs/simulation.md: the MuJoCo study), the implicit-fast integrator."""
    s = mujoco.MjSpec()
    s.modelname = "tacframe"
    o = s.option
    o.timestep = float(p["time_step_s"])
    o.cone = CONES[p["cone"]]
    o.impratio = float(p["impratio"])
    o.iterations = int(p["solver_iterations"])
    o.tolerance = float(p["solver_tolerance"])
    o.noslip_iterations = int(p["noslip_iterations"])
    o.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    s.visual.global_.offwidth = 640
    s.visual.global_.offheight = 480
    s.worldbody.add_light(pos=[0.3, -0.3, 1.2], dir=[-0.3, 0.3, -1.0])
    s.worldbody.add_geom(name=TABLE, type=mujoco.mjtGeom.mjGEOM_PLANE, size=[2, 2, 0.1],
                         contype=0, conaffinity=0, rgba=[0.85, 0.85, 0.8, 1])
    return s


def add_hand(s: mujoco.MjSpec, max_opening_mm: float, arm_solref: list[float]) -> None:
    """The hand: a free body welded to a mocap target that the arm moves. MuJoCo's friction acts
    on velocities, and a mocap body, set pose by pose, has none: pads carried by it slid through
    a held object at the arm's full speed. The weld gives the hand real motion; the palm's
    weight is compensated, as an arm's controller does."""
    start = list(HAND_START_M)
    s.worldbody.add_body(name="hand_target", mocap=True, pos=start)
    hand = s.worldbody.add_body(name="hand", pos=start, gravcomp=1.0)
    hand.add_freejoint()
    hand.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.03, 0.05, 0.01], pos=[0, 0, 0.10],
                  contype=0, conaffinity=0, group=1, rgba=[0.3, 0.3, 0.3, 1], mass=PALM_MASS_KG)
    weld = s.add_equality(type=mujoco.mjtEq.mjEQ_WELD, name1="hand", name2="hand_target",
                          objtype=mujoco.mjtObj.mjOBJ_BODY)
    weld.data[:11] = [0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 1]     # anchor, identity relative pose, torque
    weld.solref = list(arm_solref)
    half_open = max_opening_mm / 2000.0
    for side in (LEFT, RIGHT):
        name, sgn = PAD_NAMES[side], SIGN[side]
        pad = hand.add_body(name=name)
        pad.add_joint(name=name, type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, sgn, 0],
                      range=[0.0, half_open], limited=mujoco.mjtLimited.mjLIMITED_TRUE)
        pad.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_BOX, size=list(PAD_HALF_M),
                     pos=[0, sgn * PAD_HALF_M[1], 0], mass=PAD_MASS_KG, contype=0,
                     conaffinity=0, rgba=[0.1, 0.6, 0.9, 1])
        pad.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.006, 0.003, 0.05],
                     pos=[0, sgn * 0.011, 0.055], contype=0, conaffinity=0, group=1, mass=0,
                     rgba=[0.4, 0.4, 0.4, 1])
        s.add_actuator(name=name, target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT,
                       gainprm=[1.0] + [0.0] * 9)
    eq = s.add_equality(type=mujoco.mjtEq.mjEQ_JOINT, name1=PAD_NAMES[LEFT],
                        name2=PAD_NAMES[RIGHT])
    eq.data[:5] = [0.0, 1.0, 0.0, 0.0, 0.0]        # q_left = q_right
    # As stiff as the step allows (MuJoCo keeps a time constant at two steps or more): at the
    # default 20 ms a 2 N side load shoved the pads 1.3 mm off centre.
    eq.solref = [COUPLING_TIME_CONSTANT_S, 1.0]


def box_inertia(mass_kg: float, size_m) -> list[float]:
    L, W, H = size_m
    return [mass_kg / 12 * (W * W + H * H), mass_kg / 12 * (L * L + H * H),
            mass_kg / 12 * (L * L + W * W)]


def add_builtin(b: Built, spec: sim_objects.ObjectSpec, com_shift_m) -> None:
    """A built-in object from its engine-free description, its centre of mass moved by
    ``com_shift_m`` (m, in O) from the model's."""
    s = b.spec
    body = s.worldbody.add_body(name=OBJECT)
    body.add_freejoint()
    com = np.asarray(sim_objects.nominal_com_m(spec)) + np.asarray(com_shift_m, float)
    body.explicitinertial = True
    body.mass = spec.mass_kg
    body.ipos = com.tolist()
    body.inertia = box_inertia(spec.mass_kg, spec.size_m)
    color = [0.8, 0.5, 0.2, 1]
    for i, part in enumerate(sim_objects.parts(spec)):
        name = f"{OBJECT}_{i}"
        if part.kind == "box":
            body.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_BOX, size=list(part.half_m),
                          pos=list(part.position_m), contype=0, conaffinity=0, mass=0, rgba=color,
                          group=OBJECT_GROUP)
        else:
            mesh = s.add_mesh(name=name)
            mesh.uservert = np.asarray(part.vertices_m, float).ravel().tolist()
            body.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_MESH, meshname=name,
                          pos=list(part.position_m), contype=0, conaffinity=0, mass=0, rgba=color,
                          group=OBJECT_GROUP)
        b.object_geoms.append(name)
    if spec.inner_mass_kg > 0:
        # The liquid: a point mass on a damped prismatic joint along x, within the travel.
        r = sim_objects.INNER_RADIUS_M
        liquid = body.add_body(name="liquid", pos=np.asarray(com_shift_m, float).tolist())
        liquid.add_joint(name="liquid", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1, 0, 0],
                         range=[-spec.inner_travel_m, spec.inner_travel_m],
                         limited=mujoco.mjtLimited.mjLIMITED_TRUE,
                         damping=sim_objects.INNER_DAMPING_N_S_M,
                         frictionloss=sim_objects.INNER_FRICTION_N)
        liquid.explicitinertial = True
        liquid.mass = spec.inner_mass_kg
        liquid.inertia = [0.4 * spec.inner_mass_kg * r * r] * 3


# A compliant contact's constant impedance: MuJoCo's steady contact force is then linear in the
# penetration, f = k m_eff d / (1 - d) x, for the reference stiffness k (solref -k, in s⁻²).
COMPLIANT_IMPEDANCE = 0.9


def compliant_solref(stiffness_n_m: float, damping_n_s_m: float, object_mass_kg: float):
    """MuJoCo's direct (solref, solimp) for a contact of ``stiffness_n_m`` and ``damping_n_s_m``
    at each point, as Bullet applies them: with a constant impedance d, a contact's force is
    k m_eff d / (1 - d) per metre, m_eff the contact's effective mass, here the object against
    the two coupled pads, 1 / (1 / m + 1 / (2 m_pad)) (MuJoCo's own diagonal, efc_diagA, agrees
    within 5 % for 30-240 g). Measured, the contact comes out about 12 % stiffer than asked
    (the eraser at 10 N: 1.47 mm where 1500 N/m at its 4 points gives 1.67; PyBullet 1.68)."""
    d = COMPLIANT_IMPEDANCE
    m_eff = 1.0 / (1.0 / object_mass_kg + 1.0 / (2.0 * PAD_MASS_KG))
    scale = (1.0 - d) / (d * m_eff)
    return [-stiffness_n_m * scale, -damping_n_s_m * scale], [d, d]


def object_pairs(b: Built, p: dict, friction: float, torsion_friction: float,
                 solref: list[float], obstacle_friction: list[float],
                 impedance: list[float] | None = None) -> None:
    """The object's contacts: with each pad, the table and each obstacle (explicit pairs).
    ``impedance``: (d0, dwidth) instead of the world's, for a compliant object."""
    s = b.spec
    d0, dwidth, width = p["contact_solimp"]
    if impedance is not None:
        d0, dwidth = impedance
    solimp = [d0, dwidth, width, 0.5, 2.0]             # midpoint, power: MuJoCo's defaults
    # Friction always takes the rigid contacts' solref: a compliant object yields under the
    # normal load, and does not creep faster below the friction cone (at the compliant solref's
    # damping a held eraser crept 2.8 mm/s under a 2 N push, a ninth of its cone).
    rigid = [p["contact_time_constant_s"], p["contact_damping_ratio"]]
    for g in b.object_geoms:
        for side in (LEFT, RIGHT):
            s.add_pair(geomname1=PAD_NAMES[side], geomname2=g, condim=4,
                       friction=[PAD_FRICTION * friction] * 2 + [PAD_SPIN_M * torsion_friction,
                                                                 0.0, 0.0],
                       solref=solref, solreffriction=rigid, solimp=solimp)
        s.add_pair(geomname1=TABLE, geomname2=g, condim=3,
                   friction=[p["table_friction"] * friction] * 2 + [0.0] * 3,
                   solref=solref, solreffriction=rigid, solimp=solimp)
        for og, mu in zip(b.obstacle_geoms, obstacle_friction):
            s.add_pair(geomname1=og, geomname2=g, condim=3,
                       friction=[mu * friction] * 2 + [0.0] * 3, solref=solref,
                       solreffriction=rigid, solimp=solimp)


def _obstacle_geom(s, name, geom_type, ob, **kw):
    from tacframe.geometry import rpy_world
    roll, pitch, yaw = ob.rpy_rad
    s.worldbody.add_geom(name=name, type=geom_type, pos=list(ob.position_m),
                         quat=wxyz(rpy_world([yaw, pitch, roll])), contype=0, conaffinity=0,
                         rgba=[0.5, 0.5, 0.55, 1], **kw)
    return [name]


def _urdf_obstacle(s, name, ob):
    """A URDF obstacle, fixed: MuJoCo's own URDF import, attached at the obstacle's pose."""
    from tacframe.geometry import rpy_world
    child = mujoco.MjSpec.from_file(ob.dims["path"])
    scale = ob.dims["scale"]
    if scale != 1.0:
        for mesh in child.meshes:
            mesh.scale = [x * scale for x in mesh.scale]
        for g in child.geoms:
            g.size = [x * scale for x in g.size]
            g.pos = [x * scale for x in g.pos]
    roll, pitch, yaw = ob.rpy_rad
    frame = s.worldbody.add_frame(pos=list(ob.position_m),
                                  quat=wxyz(rpy_world([yaw, pitch, roll])))
    s.attach(child, frame=frame, prefix=f"{name}_")
    names = []
    for i, g in enumerate(s.geoms):
        if g.name.startswith(f"{name}_") or (not g.name and g.parent.name.startswith(f"{name}_")):
            if not g.name:
                g.name = f"{name}_g{i}"
            g.contype = g.conaffinity = 0
            names.append(g.name)
    return names


OBSTACLES = {
    "box": lambda s, n, ob: _obstacle_geom(s, n, mujoco.mjtGeom.mjGEOM_BOX, ob,
                                           size=[x / 2 for x in ob.dims["size_m"]]),
    "cylinder": lambda s, n, ob: _obstacle_geom(s, n, mujoco.mjtGeom.mjGEOM_CYLINDER, ob,
                                                size=[ob.dims["radius_m"],
                                                      ob.dims["length_m"] / 2, 0]),
    "sphere": lambda s, n, ob: _obstacle_geom(s, n, mujoco.mjtGeom.mjGEOM_SPHERE, ob,
                                              size=[ob.dims["radius_m"], 0, 0]),
    "urdf": _urdf_obstacle,
}


def add_obstacles(b: Built, obstacles) -> list[float]:
    """Fixed geoms for ``world.obstacles``; the friction of each geom, in order."""
    frictions = []
    for i, ob in enumerate(obstacles):
        names = OBSTACLES[ob.shape](b.spec, f"obstacle{i}", ob)
        b.obstacle_geoms += names
        frictions += [ob.friction] * len(names)
    return frictions
