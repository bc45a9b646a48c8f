"""The simulated world: PyBullet in DIRECT mode (GUI on request), a table, an object, a hand.

Physics parameters and why (``docs/simulation.md`` has the full table):

- **time step 1/960 s**, 32 steps per 30 Hz control cycle: the coarsest step at which the
  outcomes converge (docs/simulation.md has the study). At PyBullet's default 1/240 s a light,
  slim body chatters against the table: the glue stick's tip contact flipped its friction every
  step and rocked the stick about its own axis (median 8.5°/s, 1.0°/s at 1/960 s) until it slid
  out of the grasp. At 1/720 s the ablation bench has converged but the randomised sweep has not
  (5 of 19 air glue sticks stall that 1/960 and 1/1920 s turn).
- **solver iterations 60**: a grasp is a stiff, redundant contact set (two pads, a table); fewer
  iterations let the pads creep through the object under a few newtons. The solver may stop
  early below PyBullet's residual threshold, 1e-7 (set explicitly; 1e-5 is not converged).
- **gel pads**: lateral friction μ_pad = 1.0 (silicone on dry surfaces is grippy). Each pad's
  face is ``pad_face_tiles`` N x N compliant tiles (4 by default; :func:`pad_tiles`). A rigid
  box touches a convex mesh's facet at one point, at a corner or an edge where the gel would
  spread the load; the tiles spread it by their own sinking, each point's force its share of
  the gel's stiffness times its depth, and Bullet's friction anchors keep the compliant
  contact from creeping below the friction cone. ``pad_face_tiles: 0`` is one rigid box in
  PyBullet's default stiff contact. Either way the tactile model computes the gel's markers
  from the contacts, and its own compliance does not feed back into the physics.
- **spinning friction on the pads only** (``PAD_SPIN_M``, objects 0): the gel patch's torsional
  friction around each contact point. Bullet combines spin_A μ_B + spin_B μ_A, so each point
  resists μ_object (2/3) a N of torsion; without it a line or point contact (a cylinder, the
  mouse) has no torsional grip at all.
- **table**: PyBullet's plane, μ = 0.6 (laminate).

The hand and its frames are tacframe.sim.hand's, as in every engine.
"""
from __future__ import annotations

import math

import numpy as np
import pybullet as pb
import pybullet_data

from tacframe.errors import DriverError, ObjectRefused
from tacframe.geometry import quaternion_xyzw
from tacframe.sim import disturbances as sim_disturbances
from tacframe.sim import objects as sim_objects
from tacframe.sim import obstacles as sim_obstacles
from tacframe.sim.base import SimWorld
from tacframe.sim.rolls import planned_layout
from tacframe.sim.hand import LEFT, PAD_FRICTION, PAD_HALF_M, PAD_MASS_KG, PAD_SPIN_M, RIGHT
from tacframe_pybullet import disturbances, grasp, objects, obstacles

FINGER_COUPLING_MAX_N = 1000.0          # what the finger linkage bears along the closing axis


def pad_tiles(n: int) -> tuple[list, list, float]:
    """A pad face of n x n tiles: their half extents and centres in the pad link's frame at the
    +y side (the -y pad mirrors y), and each contact point's stiffness (N/m).

    The gel's normal stiffness over the whole face (the tactile model's k_n per marker times
    the markers on the pad: 0.1 N/mm x 400 = 40 N/mm) is shared among the tiles, one n² th
    each, so that a face pressing every tile at one point is as stiff as the gel. Bullet applies
    the stiffness at each contact point: a convex mesh meets a tile at about one (the blob of
    tests/plugins/pybullet/test_pad_tiles.py: 14 points a pad), a box's face at up to four, up
    to four times stiffer. PyBullet's compound shape keeps its first 16 children and drops the
    rest without a word, so n is at most 4."""
    from tacframe.sim.gel import GelParams
    g = GelParams()
    hx, hy, hz = PAD_HALF_M
    tx, tz = hx / n, hz / n
    centres = [[-hx + tx * (2 * i + 1), hy, -hz + tz * (2 * k + 1)]
               for i in range(n) for k in range(n)]
    markers = (2 * hx * 1000.0 / g.pitch_mm) * (2 * hz * 1000.0 / g.pitch_mm)
    face_n_per_m = g.normal_stiffness_n_per_mm * 1000.0 * markers
    return [[tx, hy, tz]] * len(centres), centres, face_n_per_m / (n * n)


def quat(R: np.ndarray) -> list[float]:
    """Rotation matrix -> PyBullet quaternion [x, y, z, w]."""
    return quaternion_xyzw(R)


def matrix(q) -> np.ndarray:
    return np.array(pb.getMatrixFromQuaternion(q)).reshape(3, 3)


class PyBulletWorld(SimWorld):
    """The shared resource of the PyBullet plugin (kind ``world``, name ``pybullet``)."""

    def __init__(self, params: dict, ctx) -> None:
        super().__init__(params, ctx)
        self.client: int | None = None

    # -- lifecycle -------------------------------------------------------------------------
    def open(self) -> None:
        mode = pb.GUI if self.p["gui"] else pb.DIRECT
        self.client = pb.connect(mode)
        if self.client < 0:
            raise DriverError("pybullet: could not connect (GUI needs a display)")
        c = self.client
        pb.resetSimulation(physicsClientId=c)
        self.forget_readings()                   # a new scene: no reading is of it yet
        pb.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=c)
        pb.setPhysicsEngineParameter(fixedTimeStep=self.dt, numSolverIterations=self.p["solver_iterations"],
                                     solverResidualThreshold=self.p["solver_residual_threshold"],
                                     deterministicOverlappingPairs=1, physicsClientId=c)
        pb.setGravity(0, 0, -9.81, physicsClientId=c)
        self.plane = pb.loadURDF("plane.urdf", physicsClientId=c)
        pb.changeDynamics(self.plane, -1, lateralFriction=self.p["table_friction"], physicsClientId=c)
        self._obstacles()
        self._build_hand()
        self._spawn_object()
        self._disturbances()
        self._grasp()

    def close(self) -> None:
        if self.client is None:
            return
        from tacframe_pybullet.picture import render_png
        self.save_picture(render_png)
        pb.disconnect(physicsClientId=self.client)
        self.client = None
        self.release_files()

    # -- time ------------------------------------------------------------------------------
    def _physics_step(self) -> None:
        self._apply_disturbances()
        pb.stepSimulation(physicsClientId=self.client)

    def set_gravity(self, g_m_s2) -> None:
        pb.setGravity(*[float(x) for x in g_m_s2], physicsClientId=self.client)

    # -- building ----------------------------------------------------------------------------
    def _obstacles(self) -> None:
        """Fixed bodies from ``world.obstacles`` (obstacles.py); the controller is never told
        of them."""
        self.obstacles = [obstacles.build(self.client, ob, f"world.obstacles.{i}")
                          for i, ob in enumerate(sim_obstacles.parse(self.p["obstacles"]))]

    def _build_hand(self) -> None:
        c = self.client
        palm_col = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=[0.03, 0.05, 0.01],
                                           collisionFramePosition=[0, 0, 0.10], physicsClientId=c)
        palm_vis = pb.createVisualShape(pb.GEOM_BOX, halfExtents=[0.03, 0.05, 0.01],
                                        visualFramePosition=[0, 0, 0.10],
                                        rgbaColor=[0.3, 0.3, 0.3, 1], physicsClientId=c)
        pads = []
        tiles = self.p["pad_face_tiles"]
        if tiles:
            halves, centres, tile_k = pad_tiles(tiles)
        for side in (LEFT, RIGHT):
            sgn = 1.0 if side == LEFT else -1.0
            if tiles:
                col = pb.createCollisionShapeArray(
                    [pb.GEOM_BOX] * len(centres), halfExtents=halves,
                    collisionFramePositions=[[x, sgn * y, z] for x, y, z in centres],
                    physicsClientId=c)
            else:
                col = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=list(PAD_HALF_M),
                                              collisionFramePosition=[0, sgn * PAD_HALF_M[1], 0],
                                              physicsClientId=c)
            vis = pb.createVisualShapeArray(
                [pb.GEOM_BOX, pb.GEOM_BOX],
                halfExtents=[list(PAD_HALF_M), [0.006, 0.003, 0.05]],
                visualFramePositions=[[0, sgn * PAD_HALF_M[1], 0], [0, sgn * 0.011, 0.055]],
                rgbaColors=[[0.1, 0.6, 0.9, 1], [0.4, 0.4, 0.4, 1]], physicsClientId=c)
            pads.append((col, vis, [0, 1.0 * sgn, 0]))
        self.hand = pb.createMultiBody(
            1.0, palm_col, palm_vis, [0, 0, 0.3], [0, 0, 0, 1],
            linkMasses=[0.05, 0.05], linkCollisionShapeIndices=[p[0] for p in pads],
            linkVisualShapeIndices=[p[1] for p in pads], linkPositions=[[0, 0, 0], [0, 0, 0]],
            linkOrientations=[[0, 0, 0, 1]] * 2, linkInertialFramePositions=[[0, 0, 0]] * 2,
            linkInertialFrameOrientations=[[0, 0, 0, 1]] * 2, linkParentIndices=[0, 0],
            linkJointTypes=[pb.JOINT_PRISMATIC] * 2, linkJointAxis=[p[2] for p in pads],
            physicsClientId=c)
        pb.setCollisionFilterGroupMask(self.hand, -1, 0, 0, physicsClientId=c)
        half_open = self.p["max_opening_mm"] / 2000.0
        for j in (LEFT, RIGHT):
            # No linearDamping/angularDamping here: PyBullet 3.2.7 ignores the whole call when a
            # link is given either (tests/plugins/pybullet: the pads' friction and travel).
            pb.changeDynamics(self.hand, j, lateralFriction=PAD_FRICTION, spinningFriction=PAD_SPIN_M,
                              rollingFriction=0.0, jointLowerLimit=0.0, jointUpperLimit=half_open,
                              physicsClientId=c)
            if tiles:     # critically damped against the pad's own mass
                pb.changeDynamics(self.hand, j, contactStiffness=tile_k,
                                  contactDamping=2.0 * math.sqrt(tile_k * PAD_MASS_KG),
                                  frictionAnchor=1, physicsClientId=c)
            pb.setJointMotorControl2(self.hand, j, pb.VELOCITY_CONTROL, force=0, physicsClientId=c)
        # The fingers of a parallel gripper are coupled (a linkage or a rack): they close and open
        # symmetrically, so a load along the closing axis cannot shove the object and both pads
        # sideways. A gear constraint q_left = q_right stands for it; without it a 2 N side load
        # drifted a held stick 11.5 mm off centre (tests/plugins/pybullet/test_rig.py).
        self.finger_coupling = pb.createConstraint(self.hand, LEFT, self.hand, RIGHT, pb.JOINT_GEAR,
                                                   [0, 1, 0], [0, 0, 0], [0, 0, 0],
                                                   physicsClientId=c)
        pb.changeConstraint(self.finger_coupling, gearRatio=-1, maxForce=FINGER_COUPLING_MAX_N,
                            physicsClientId=c)
        self.hand_constraint = pb.createConstraint(self.hand, -1, -1, -1, pb.JOINT_FIXED, [0, 0, 0],
                                                   [0, 0, 0], [0, 0, 0.3], physicsClientId=c)
        pb.changeConstraint(self.hand_constraint, maxForce=self.p["arm_max_force_n"],
                            physicsClientId=c)

    def attach_hand(self, body: int, link: int, R_link_H: np.ndarray) -> None:
        """Carry the hand on another body's link (an arm's end effector) instead of the world:
        the hand's origin at the link's, rotated by R_link_H."""
        c = self.client
        pb.removeConstraint(self.hand_constraint, physicsClientId=c)
        self.hand_constraint = pb.createConstraint(body, link, self.hand, -1, pb.JOINT_FIXED,
                                                   [0, 0, 0], [0, 0, 0], [0, 0, 0],
                                                   parentFrameOrientation=quat(R_link_H),
                                                   physicsClientId=c)
        pb.changeConstraint(self.hand_constraint, maxForce=self.p["arm_max_force_n"],
                            physicsClientId=c)

    def _spawn_object(self) -> None:
        name = self.p["object"]
        c = self.client
        if name in sim_objects.BUILTIN:
            spec, self.com_shift_K = sim_objects.builtin(self.p, self.grasp_x_m)
            self.obj = objects.spawn_builtin(c, spec, [0, 0, 1.0], [0, 0, 0, 1], self.com_shift_K)
            self.R_KO = np.eye(3)   # object (base link) frame O -> canonical K (long x, small y)
        else:                       # a URDF or a mesh (world.object's check, tacframe.sim.params)
            self.com_shift_K = np.zeros(3)
            self.obj = objects.spawn_urdf(
                c, self.object_urdf(), [0, 0, 1.0], [0, 0, 0, 1], scale=self.p["object_scale"],
                length_mm=self.p["object_length_mm"], mass_kg=self.p["object_mass_kg"],
                inertia_from_file=self.p["object_inertia_from_file"], name=self.p["object"])
            self.R_KO = self.obj.geometry.axes_B.T
        L, W, H = self.obj.size_m
        # A URDF object's sections are tested by the grasp planner (a neck may fit where the
        # object's overall width does not).
        if self.obj.geometry is None and W * 1000.0 > self.p["max_opening_mm"] - 2.0:
            raise ObjectRefused(f"refused, too wide: the object is {W * 1000:.0f} mm across its "
                                f"smallest dimension; the gripper opens "
                                f"{self.p['max_opening_mm']:.0f} mm", key="world.object")
        self.object_body = self.obj.body

    def _disturbances(self) -> None:
        items = list(self.p["disturbances"] or [])
        if self.obj.spec is not None and self.obj.spec.name == "charger" and self.p["charger_cable"]:
            items.append(sim_disturbances.CHARGER_CABLE)
        self.disturbances = sim_disturbances.parse(items)

    # -- the initial grasp -------------------------------------------------------------------
    def _grasp(self) -> None:
        c = self.client
        if self.obj.geometry is None:
            # A built-in object is laid out from its model: symmetric about the grasp plane, the
            # grasp point on its long axis, relative to the true centre of mass.
            hand_pos, R_GH, R_HO = self.initial_layout()
            R_GO = R_GH @ R_HO
            L, W, H = self.obj.size_m
            grasp_K = np.array([self.grasp_x_m(L), 0.0, 0.0]) - self.com_shift_K
            obj_pos = hand_pos - R_GO @ (self.R_KO.T @ grasp_K)
            width = W
        else:
            hand_pos, R_GH, R_GO, grasp_K, width = planned_layout(self, grasp.plan_in_world)
            obj_pos = hand_pos - R_GO @ (self.R_KO.T @ grasp_K) - R_GO @ self.obj.com_B
        pb.resetBasePositionAndOrientation(self.obj.body, obj_pos.tolist(), quat(R_GO),
                                           physicsClientId=c)
        if self.scenario == "contact":
            drop = self._object_gap_m() - self.p["contact_depth_m"]
            hand_pos = hand_pos - np.array([0, 0, drop])
            obj_pos = obj_pos - np.array([0, 0, drop])
            pb.resetBasePositionAndOrientation(self.obj.body, obj_pos.tolist(), quat(R_GO),
                                               physicsClientId=c)
        pb.resetBasePositionAndOrientation(self.hand, hand_pos.tolist(), quat(R_GH),
                                           physicsClientId=c)
        pb.changeConstraint(self.hand_constraint, hand_pos.tolist(), quat(R_GH),
                            maxForce=self.p["arm_max_force_n"], physicsClientId=c)
        half = width / 2 + 0.002
        for j in (LEFT, RIGHT):
            pb.resetJointState(self.hand, j, half, physicsClientId=c)
        # Hold the object where it is while the pads close, then let go of it.
        hold = pb.createConstraint(self.hand, -1, self.obj.body, -1, pb.JOINT_FIXED, [0, 0, 0],
                                   (R_GH.T @ (obj_pos - hand_pos)).tolist(), [0, 0, 0],
                                   parentFrameOrientation=quat(R_GH.T @ R_GO),
                                   physicsClientId=c)
        self.grasp_force_n = float(self.p["grasp_force_n"])
        self.hand_pose0 = (hand_pos, R_GH)
        self._closing = True
        # The pads approach at a gripper's closing speed, pushing with at most the grasp force
        # (a velocity motor limited to it). Driven by the force alone, a 50 g pad hit at about
        # 1 m/s (4 mm per 1/240 s step) and sank 1.7 mm into the stapler's base plate, where it
        # stayed (opening 30.7 mm on a 34 mm object, 12 and 14 N on the pads for 10 N).
        v = self.p["closing_speed_mm_s"] / 1000.0
        for _ in range(int(0.25 / self.dt)):
            for hook in self._step_hooks:
                hook(self.dt)
            for j in (LEFT, RIGHT):
                pb.setJointMotorControl2(self.hand, j, pb.VELOCITY_CONTROL, targetVelocity=-v,
                                         force=self.grasp_force_n, physicsClientId=c)
            pb.stepSimulation(physicsClientId=c)
        for j in (LEFT, RIGHT):    # the velocity motors off: from here the pads are force-driven
            pb.setJointMotorControl2(self.hand, j, pb.VELOCITY_CONTROL, force=0, physicsClientId=c)
        self._close_pads(self.grasp_force_n)
        pb.removeConstraint(hold, physicsClientId=c)
        self._closing = False

    def _close_pads(self, force_n: float) -> None:
        for j in (LEFT, RIGHT):
            pb.setJointMotorControl2(self.hand, j, pb.TORQUE_CONTROL, force=-force_n,
                                     physicsClientId=self.client)

    def _object_gap_m(self) -> float:
        """How far the object's lowest point is above the table (m): a built-in's AABB (its
        model is exact primitives and hulls); a URDF object's as the narrow phase sees it, which
        is what touches: a convex mesh carries a collision margin, so the table meets it about
        1 mm below its lowest vertex."""
        c = self.client
        if self.obj.geometry is None:
            return float(pb.getAABB(self.obj.body, -1, physicsClientId=c)[0][2])
        pos, q = pb.getBasePositionAndOrientation(self.obj.body, physicsClientId=c)
        lowest_z = float((self.obj.geometry.points_B @ matrix(q).T + np.array(pos))[:, 2].min())
        near = pb.getClosestPoints(self.obj.body, self.plane, lowest_z + 0.01, physicsClientId=c)
        return min([lowest_z] + [float(cp[8]) for cp in near])

    # -- per-step physics --------------------------------------------------------------------
    def _apply_disturbances(self) -> None:
        if self.disturbances:
            disturbances.apply(self, self.disturbances)

    # -- reading -----------------------------------------------------------------------------
    def hand_pose(self) -> tuple[np.ndarray, np.ndarray]:
        pos, q = pb.getBasePositionAndOrientation(self.hand, physicsClientId=self.client)
        return np.array(pos), matrix(q)

    def object_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Centre-of-mass position (of all links) and R_GK (canonical object frame) in the world."""
        pos, q = pb.getBasePositionAndOrientation(self.obj.body, physicsClientId=self.client)
        R_GB = matrix(q)
        return np.array(pos) + R_GB @ self.obj.com_B, R_GB @ self.R_KO.T

    def pad_normal_force(self, side: int) -> float:
        return pad_normal_force(self, side)

    def pad_pose(self, side: int) -> tuple[np.ndarray, np.ndarray]:
        st = pb.getLinkState(self.hand, side, computeForwardKinematics=1, physicsClientId=self.client)
        return np.array(st[4]), matrix(st[5])


def pad_contacts(world: PyBulletWorld, side: int):
    """PyBullet's contact points between the object (A) and one pad (B). Once the world runs,
    kept for the physics step they were read at: the gripper's measured force and the pad's
    tactile frame read the same contacts."""
    return world.step_cached(("pad contacts", side), lambda: pb.getContactPoints(
        bodyA=world.object_body, bodyB=world.hand, linkIndexB=side, physicsClientId=world.client))


def friction_on_pad_sign(normal: np.ndarray, dir1: np.ndarray, dir2: np.ndarray) -> np.ndarray:
    """Per contact point (rows of ``pad_contacts``' contactNormalOnB, lateralFrictionDir1 and
    lateralFrictionDir2, world frame), the sign that turns PyBullet's lateral friction into the
    force on the pad, B: +1 or -1.

    PyBullet reports each point's friction as the force on the body its collision pair had
    first, whatever order ``getContactPoints`` is asked in: when it reports the pair the other
    way round it flips the normal but not the friction directions. The directions tell the order:
    the multibody solver takes them from the pair's own normal n0 (``btPlaneSpace1``), so that
    dir1 x dir2 = n0, and the reported normal is n0 or -n0. Reported as computed (the object
    first: (dir1 x dir2) . n = +1, as for the convex hulls of a V-HACD compound), the friction is
    the force on the object, and the pad takes its opposite; reported swapped (-1, as for one
    convex shape or a primitive against the pad's box), it is the force on the pad already.
    Checked by equilibrium: a held object, gravity off, pushed; the pads' forces sum to the push
    (tests/plugins/sim/test_engines.py)."""
    handedness = np.einsum("ij,ij->i", np.cross(dir1, dir2), normal)
    return np.where(handedness > 0.0, -1.0, 1.0)


def pad_normal_force(world: PyBulletWorld, side: int) -> float:
    return float(sum(cp[9] for cp in pad_contacts(world, side)))
