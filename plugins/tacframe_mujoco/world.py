"""The simulated world on MuJoCo: a table, an object, the hand (scene.py has the model).

Physics parameters and why (``docs/simulation.md``, MuJoCo, has the study):

- **time step 1/960 s**, implicit-fast integration, elliptic friction cones, ``impratio`` 10:
  MuJoCo's soft contacts let a held object creep at a speed that falls as 1/impratio (a 60 g
  box at 10 N: 0.44 mm/s at 1, 0.04 mm/s at 10).
- **contact softness** ``solref`` (5 ms, 1): the contacts' time constant, at least two steps;
  a held object sinks 0.16 mm into each pad at 10 N.

The world's clock is tacframe.sim.base's, the drivers' behaviour tacframe.sim.drivers'; this is
MuJoCo's side of them.
"""
from __future__ import annotations

import os

if not os.environ.get("DISPLAY"):
    os.environ.setdefault("MUJOCO_GL", "egl")     # headless rendering for picture_path

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from tacframe.errors import ConfigError, DriverError, ObjectRefused  # noqa: E402
from tacframe.sim import disturbances, obstacles  # noqa: E402
from tacframe.sim import objects as sim_objects  # noqa: E402
from tacframe.sim.base import SimWorld  # noqa: E402
from tacframe.sim.feasibility import check_touched  # noqa: E402
from tacframe.sim.rolls import planned_layout  # noqa: E402
from tacframe.sim.hand import LEFT, PAD_TRAVEL_END_M, RIGHT  # noqa: E402
from tacframe_mujoco import grasp, scene, urdf_object  # noqa: E402

CLOSING_S = 0.25          # how long the pads take to close on the object
SURFACE_RAY_M = 0.003     # how far behind a contact point the ray for its surface normal starts


class MuJoCoWorld(SimWorld):
    """The shared resource of the MuJoCo plugin (kind ``world``, name ``mujoco``)."""

    def __init__(self, params: dict, ctx) -> None:
        super().__init__(params, ctx)
        self.object_name = scene.OBJECT
        self.model = None
        self.data = None
        self.viewer = None

    # -- lifecycle -------------------------------------------------------------------------
    def open(self) -> None:
        b = scene.Built(scene.new_spec(self.p))
        frictions = scene.add_obstacles(b, obstacles.parse(self.p["obstacles"]))
        scene.add_hand(b.spec, self.p["max_opening_mm"], [self.p["arm_time_constant_s"], 1.0])
        self._object(b, frictions)
        try:
            self.model = b.spec.compile()
        except ValueError as exc:
            raise ConfigError(f"MuJoCo could not build the scene: {' '.join(str(exc).split())}",
                              key="world.object") from None
        self.data = mujoco.MjData(self.model)
        m = self.model
        self.body_object = m.body(self.object_name).id
        self.body_hand = m.body("hand").id
        self.mocap = m.body_mocapid[m.body("hand_target").id]
        self._target_R = None                  # the rotation the mocap target holds
        hand_free = m.body_jntadr[self.body_hand]
        self.hand_qpos = m.jnt_qposadr[hand_free]
        self.hand_dof = m.jnt_dofadr[hand_free]
        self.pad_bodies = {s: m.body(scene.PAD_NAMES[s]).id for s in (LEFT, RIGHT)}
        self.pad_geoms = {s: m.geom(scene.PAD_NAMES[s]).id for s in (LEFT, RIGHT)}
        self.pad_qpos = {s: m.joint(scene.PAD_NAMES[s]).qposadr[0] for s in (LEFT, RIGHT)}
        self.pad_dof = {s: m.joint(scene.PAD_NAMES[s]).dofadr[0] for s in (LEFT, RIGHT)}
        self.pad_act = {s: m.actuator(scene.PAD_NAMES[s]).id for s in (LEFT, RIGHT)}
        # For the per-step drive: each pad's joint position and actuator, and MuJoCo's arrays
        # (views of the same data for the data's life).
        self._pad_drives = [(int(self.pad_qpos[s]), int(self.pad_act[s])) for s in (LEFT, RIGHT)]
        self._qpos, self._ctrl = self.data.qpos, self.data.ctrl
        self.forget_readings()                   # a new scene: no reading is of it yet
        self.object_geom_ids = frozenset(m.geom(g).id for g in b.object_geoms)
        free = m.body_jntadr[self.body_object]
        self.obj_qpos = m.jnt_qposadr[free]
        self.obj_dof = m.jnt_dofadr[free]
        if self.spec is None:                   # a URDF object, measured as MuJoCo built it
            mujoco.mj_forward(m, self.data)
            self.geometry = urdf_object.measure(m, self.data, self.body_object,
                                                self.p["object"])
            g = self.geometry
            self.R_KO, self.size_m = g.axes_B.T, g.size_m.copy()
            self.points_O, self.com_O = g.points_B, g.com_B
        items = list(self.p["disturbances"] or [])
        if self.spec is not None and self.spec.name == "charger" and self.p["charger_cable"]:
            items.append(disturbances.CHARGER_CABLE)
        self.disturbances = disturbances.parse(items)
        self._grasp()
        if self.p["gui"]:
            from mujoco import viewer
            try:
                self.viewer = viewer.launch_passive(self.model, self.data)
            except Exception as exc:
                raise DriverError(f"mujoco: could not open the viewer (needs a display): "
                                  f"{exc}") from None

    def close(self) -> None:
        if self.data is None:
            return
        from tacframe_mujoco.picture import render_png
        self.save_picture(render_png)
        if self.viewer is not None:
            self.viewer.close()
            self.viewer = None
        self.data = None
        self.release_files()

    # -- building ----------------------------------------------------------------------------
    def _object(self, b: scene.Built, obstacle_frictions: list[float]) -> None:
        name = self.p["object"]
        if name in sim_objects.BUILTIN:
            spec, self.com_shift_K = sim_objects.builtin(self.p, self.grasp_x_m)
            scene.add_builtin(b, spec, self.com_shift_K)
            self.spec = spec
            self.R_KO = np.eye(3)
            self.size_m = np.array(spec.size_m)
            self.points_O = np.concatenate([_part_points(pt) for pt in sim_objects.parts(spec)])
            self.com_O = np.asarray(sim_objects.nominal_com_m(spec)) + self.com_shift_K
        else:                       # a URDF or a mesh (world.object's check, tacframe.sim.params)
            self._urdf_object(b, self.object_urdf(), obstacle_frictions)
            return
        self.geometry = None
        W = self.size_m[1]
        if W * 1000.0 > self.p["max_opening_mm"] - 2.0:
            raise ObjectRefused(f"refused, too wide: the object is {W * 1000:.0f} mm across its "
                                f"smallest dimension; the gripper opens "
                                f"{self.p['max_opening_mm']:.0f} mm", key="world.object")
        friction = spec.friction
        slide = friction * (min(spec.anisotropic_friction) if spec.anisotropic_friction else 1.0)
        impedance = None
        if spec.contact_stiffness_n_m is not None:
            solref, impedance = scene.compliant_solref(spec.contact_stiffness_n_m,
                                                       spec.contact_damping, spec.mass_kg)
        else:
            solref = [self.p["contact_time_constant_s"], self.p["contact_damping_ratio"]]
        scene.object_pairs(b, self.p, slide, friction, solref, obstacle_frictions, impedance)

    def _urdf_object(self, b: scene.Built, path: str, obstacle_frictions: list[float]) -> None:
        """A user's URDF object (urdf_object.py), scaled by ``object_scale`` or to a long side
        of ``object_length_mm`` (which wins), its total mass set to ``object_mass_kg``."""
        scale = self.p["object_scale"]
        if self.p["object_length_mm"] is not None:
            natural = self._natural_length_m(path)
            scale = self.p["object_length_mm"] / 1000.0 / natural
        child, friction = urdf_object.load(path, scale, self.p["object_inertia_from_file"],
                                           self.p["object_mass_kg"], scene.OBJECT_GROUP)
        root = child.worldbody.first_body()
        if root is None:
            raise ConfigError(f"{path}: no link to hold", key="world.object")
        self.object_name = urdf_object.PREFIX + root.name
        frame = b.spec.worldbody.add_frame()
        b.spec.attach(child, frame=frame, prefix=urdf_object.PREFIX)
        body = b.spec.body(self.object_name)
        body.add_freejoint()
        for i, g in enumerate(_subtree_geoms(body)):
            g.name = f"{scene.OBJECT}_{i}"
            b.object_geoms.append(g.name)
        self.spec = None
        self.object_friction = friction
        self.com_shift_K = np.zeros(3)
        solref = [self.p["contact_time_constant_s"], self.p["contact_damping_ratio"]]
        scene.object_pairs(b, self.p, friction, friction, solref, obstacle_frictions)

    def _natural_length_m(self, path: str) -> float:
        """The object's long side at scale 1, measured as it will be held."""
        child, _ = urdf_object.load(path, 1.0, False, None, scene.OBJECT_GROUP)
        root = child.worldbody.first_body()
        if root is None:
            raise ConfigError(f"{path}: no link to hold", key="world.object")
        root.add_freejoint()
        m = urdf_object.compile_spec(child, path)
        d = mujoco.MjData(m)
        mujoco.mj_forward(m, d)
        return float(urdf_object.measure(m, d, m.body(root.name).id, path,
                                         max_length_m=None).size_m[0])

    # -- the initial grasp -------------------------------------------------------------------
    def _set_object(self, com_G: np.ndarray, R_GO: np.ndarray) -> None:
        d = self.data
        origin = com_G - R_GO @ self.com_O
        d.qpos[self.obj_qpos:self.obj_qpos + 3] = origin
        d.qpos[self.obj_qpos + 3:self.obj_qpos + 7] = scene.wxyz(R_GO)
        d.qvel[self.obj_dof:self.obj_dof + 6] = 0.0

    def set_hand_target(self, pos: np.ndarray, R: np.ndarray) -> None:
        """Where the arm puts the hand: the weld's mocap target. The arm replaces its commanded
        rotation when it turns and never edits it in place, so the same array as last time is
        the same rotation, already set (most steps only translate)."""
        self.data.mocap_pos[self.mocap] = pos
        if R is not self._target_R:
            self.data.mocap_quat[self.mocap] = scene.wxyz(R)
            self._target_R = R

    def _place_hand(self, pos: np.ndarray, R: np.ndarray) -> None:
        """The hand and its target at a pose, at rest."""
        d = self.data
        self.set_hand_target(pos, R)
        d.qpos[self.hand_qpos:self.hand_qpos + 3] = pos
        d.qpos[self.hand_qpos + 3:self.hand_qpos + 7] = scene.wxyz(R)
        d.qvel[self.hand_dof:self.hand_dof + 6] = 0.0

    def _grasp(self) -> None:
        m, d = self.model, self.data
        L, W, H = self.size_m
        if self.geometry is None:
            hand_pos, R_GH, R_HO = self.initial_layout()
            R_GO = R_GH @ R_HO
            grasp_K = np.array([self.grasp_x_m(L), 0.0, 0.0]) - self.com_shift_K
        else:
            hand_pos, R_GH, R_GO, grasp_K, W = planned_layout(self, grasp.plan_in_world)
        com_G = hand_pos - R_GO @ (self.R_KO.T @ grasp_K)
        if self.scenario == "contact":
            lowest = float((self.points_O @ R_GO.T)[:, 2].min()
                           + (com_G - R_GO @ self.com_O)[2])
            drop = np.array([0.0, 0.0, lowest - self.p["contact_depth_m"]])
            hand_pos, com_G = hand_pos - drop, com_G - drop
        self._place_hand(hand_pos, R_GH)
        self._set_object(com_G, R_GO)
        held = d.qpos[self.obj_qpos:self.obj_qpos + 7].copy()
        for s in (LEFT, RIGHT):
            d.qpos[self.pad_qpos[s]] = W / 2 + 0.002
        mujoco.mj_forward(m, d)
        self.grasp_force_n = float(self.p["grasp_force_n"])
        self.hand_pose0 = (hand_pos, R_GH)
        # The pads approach at a gripper's closing speed, pushing with at most the grasp force:
        # a damper F / v on each joint while the drive pushes with F, the object held in place.
        v = self.p["closing_speed_mm_s"] / 1000.0
        for s in (LEFT, RIGHT):
            m.dof_damping[self.pad_dof[s]] = self.grasp_force_n / v
        for _ in range(int(round(CLOSING_S / self.dt))):
            for hook in self._step_hooks:
                hook(self.dt)
            self._drive_pads(self.grasp_force_n)
            mujoco.mj_step(m, d)
            d.qpos[self.obj_qpos:self.obj_qpos + 7] = held
            d.qvel[self.obj_dof:self.obj_dof + 6] = 0.0
        for s in (LEFT, RIGHT):
            m.dof_damping[self.pad_dof[s]] = 0.0
        mujoco.mj_forward(m, d)
        if self.grasp_plan is not None:
            # MuJoCo finds each step's contacts afresh, with no manifold kept from earlier
            # steps: the points the pads make as they close are those that hold the object
            # as it is let go (tacframe.sim.feasibility.check_touched).
            check_touched(self, [self._pad_face_m(s) for s in (LEFT, RIGHT)])

    def _drive_pads(self, force_n: float) -> None:
        """Both pads pushed toward the object with ``force_n`` (N); closed on nothing, a drive
        stops at its travel end rather than push on. Runs every physics step."""
        qpos, ctrl = self._qpos, self._ctrl
        for q, a in self._pad_drives:
            ctrl[a] = 0.0 if force_n > 0 and qpos[q] <= PAD_TRAVEL_END_M else -force_n

    # -- per-step physics --------------------------------------------------------------------
    def _physics_step(self) -> None:
        d = self.data
        if self.disturbances:
            d.xfrc_applied[self.body_object] = 0.0
            self._apply_disturbances()
        mujoco.mj_step(self.model, d)
        if self.viewer is not None:
            self.viewer.sync()

    def set_gravity(self, g_m_s2) -> None:
        self.model.opt.gravity[:] = [float(x) for x in g_m_s2]

    def _apply_disturbances(self) -> None:
        d, b = self.data, self.body_object
        state = None
        for dist in self.disturbances:
            if not dist.active(self.time_s):
                continue
            if state is None:
                vel = d.qvel[self.obj_dof:self.obj_dof + 6]
                R_GB = d.xmat[b].reshape(3, 3)
                com = self.object_pose()[0]
                state = disturbances.BodyState(com, R_GB.copy(), vel[:3] + np.cross(
                    R_GB @ vel[3:], com - d.xpos[b]), R_GB @ vel[3:], self.R_KO)
            f, tq, at = disturbances.load(dist, self.time_s, self.rng, state)
            d.xfrc_applied[b, :3] += f             # MuJoCo applies it at the body's xipos
            d.xfrc_applied[b, 3:] += tq + np.cross(at - d.xipos[b], f)

    # -- reading -----------------------------------------------------------------------------
    def hand_pose(self) -> tuple[np.ndarray, np.ndarray]:
        d = self.data
        return d.xpos[self.body_hand].copy(), d.xmat[self.body_hand].reshape(3, 3).copy()

    def object_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Centre-of-mass position and R_GK (canonical object frame) in the world."""
        d, b = self.data, self.body_object
        R_GB = d.xmat[b].reshape(3, 3)
        return d.xpos[b] + R_GB @ self.com_O, R_GB @ self.R_KO.T

    def pad_pose(self, side: int) -> tuple[np.ndarray, np.ndarray]:
        d, b = self.data, self.pad_bodies[side]
        return d.xpos[b].copy(), d.xmat[b].reshape(3, 3).copy()

    def _pad_hits(self, side: int):
        """The active contacts between one pad and the object, pressing ones only: their
        indices, each one's force in its contact frame (normal first; (K, 6)), and each one's
        sense (K,), +1 where the pad is the contact's first geom and -1 where it is the second.
        MuJoCo orders a pair's geoms by type (a cylinder's or a sphere's contact with the box
        pad lists the object first), and the contact frame's normal points from the first to
        the second. Once the world runs, kept for the physics step they were read at: the
        gripper's measured force and the pad's tactile frame read the same contacts."""
        return self.step_cached(("pad hits", side), lambda: self._read_pad_hits(side))

    def _read_pad_hits(self, side: int):
        m, d = self.model, self.data
        n = d.ncon
        pad, objects = self.pad_geoms[side], self.object_geom_ids
        ours, senses = [], []                    # a few contacts: plain Python beats numpy here
        for i, (a, b) in enumerate(d.contact.geom[:n].tolist() if n else ()):
            if a == pad and b in objects:
                ours.append(i)
                senses.append(1.0)
            elif b == pad and a in objects:
                ours.append(i)
                senses.append(-1.0)
        if not ours:
            return [], np.zeros((0, 6)), np.zeros(0)
        forces = np.zeros((len(ours), 6))
        for row, i in zip(forces, ours):
            mujoco.mj_contactForce(m, d, i, row)
        pressing = forces[:, 0] > 0
        hits = [i for i, p in zip(ours, pressing.tolist()) if p]
        return hits, forces[pressing], np.array(senses)[pressing]

    def pad_contacts(self, side: int):
        """The contacts between one pad and the object: (positions (K, 3) m, normals (K, 3)
        from the pad to the object, forces on the pad (K, 3) N, normal forces (K,) N), world
        frame."""
        hits, forces, senses = self._pad_hits(side)
        if not hits:
            return np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0)
        c = self.data.contact
        pos, frames = c.pos[hits], c.frame[hits]
        # The first geom pushes the second along +normal: a pad listed first feels the force's
        # opposite, a pad listed second the force itself. Each contact's frame holds its axes
        # as rows, so the force in the world is the frame's transpose times the force in it.
        world = np.matmul(frames.reshape(-1, 3, 3).transpose(0, 2, 1), forces[:, :3, None])
        force = world[:, :, 0] * -senses[:, None]
        normals = frames[:, :3] * senses[:, None]
        return pos, normals, force, forces[:, 0]

    def _pad_face_m(self, side: int) -> np.ndarray:
        """The pressing contacts' points on one pad, in its face (its x and z), m."""
        pos, R = self.pad_pose(side)
        return ((self.pad_contacts(side)[0] - pos) @ R)[:, [0, 2]]

    def surface_normals(self, points_G: np.ndarray, normals_G: np.ndarray) -> np.ndarray:
        """The object's surface normal under each contact point, pointing from the pad into the
        object: a ray from the pad's side of the point along the contact normal, against the
        object's geoms alone. MuJoCo's contact normal on a flat pad is the pad's face normal
        wherever it touches a curved object; the gel, which conforms, takes the object's."""
        m, d = self.model, self.data
        out = np.array(normals_G, dtype=float)
        hit_normal = np.zeros(3)
        geom = np.zeros(1, dtype=np.int32)
        for i, (p, n) in enumerate(zip(points_G, normals_G)):
            start = p - SURFACE_RAY_M * n
            if mujoco.mj_ray(m, d, start, n, scene.OBJECT_GROUP_MASK, 0, -1, geom,
                             hit_normal) >= 0:
                out[i] = -hit_normal
        return out

    def pad_normal_force(self, side: int) -> float:
        return float(self._pad_hits(side)[1][:, 0].sum())

    def opening_m(self) -> float:
        d = self.data
        return float(d.qpos[self.pad_qpos[LEFT]] + d.qpos[self.pad_qpos[RIGHT]])


def _subtree_geoms(body) -> list:
    """Every geom of a spec body and its descendants (fixed links)."""
    out = list(body.geoms)
    for child in body.bodies:
        out += _subtree_geoms(child)
    return out


def _part_points(part: sim_objects.Part) -> np.ndarray:
    """A collision part's extreme points in O (a box's corners, a hull's vertices)."""
    if part.kind == "box":
        h = np.asarray(part.half_m)
        corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        return corners * h + np.asarray(part.position_m)
    return np.asarray(part.vertices_m) + np.asarray(part.position_m)
