"""The grasp planner's PyBullet half: the face map from ray tests along the closing axis
(tacframe.sim.grasp chooses the centre, tacframe.sim.feasibility checks it).

PyBullet's ray test misses most of a link whose mesh is a compound of convex pieces (a V-HACD
decomposition: the teddy's rays hit 51 of 1600 cells its vertices cover); the map is checked
against the collision points, and where rays miss them it is built from the narrow phase instead:
a thin column along y, moved by bisection, finds each face as the contacts will (``_probe_map``).
"""
from __future__ import annotations

import numpy as np
import pybullet as pb

from tacframe.sim.feasibility import check, feasible
from tacframe.sim.facemap import MAP_PITCH_M, RAYS_AGREE, rays_agree
from tacframe.sim.grasp import GraspPlan, choose, contact_table_K


def _ray_map(client: int, body: int, com_G: np.ndarray, R_GK: np.ndarray, lo_K: np.ndarray,
             hi_K: np.ndarray):
    """The faces of the object along K's y over a grid in its x-z plane: (xs, zs, y_plus,
    y_minus, hit), y_plus the first material seen from +y (NaN where a ray misses). ``lo_K``,
    ``hi_K``: the object's extent in K."""
    reach = float(np.max(np.abs(np.concatenate([lo_K, hi_K])))) + 0.05
    xs = np.arange(lo_K[0] - MAP_PITCH_M, hi_K[0] + MAP_PITCH_M, MAP_PITCH_M)
    zs = np.arange(lo_K[2] - MAP_PITCH_M, hi_K[2] + MAP_PITCH_M, MAP_PITCH_M)
    X, Z = np.meshgrid(xs, zs, indexing="ij")
    pts_K = np.stack([X.ravel(), np.zeros(X.size), Z.ravel()], axis=1)
    ey = R_GK[:, 1]
    base = com_G + pts_K @ R_GK.T
    faces = []
    for sign in (1.0, -1.0):
        start, end = base + sign * reach * ey, base - sign * reach * ey
        hits = []
        for k in range(0, len(base), 8000):        # rayTestBatch's limit per call
            hits += pb.rayTestBatch(start[k:k + 8000].tolist(), end[k:k + 8000].tolist(),
                                    physicsClientId=client)
        on = np.array([h[0] == body for h in hits])
        y = np.full(len(base), np.nan)
        if on.any():
            at = np.array([h[3] for h, o in zip(hits, on) if o]) - com_G
            y[on] = np.matmul(at[:, None, :], ey)[:, 0]   # each hit's (p - c) . ey, as one dot
        faces.append(y.reshape(X.shape))
    hit = ~np.isnan(faces[0]) & ~np.isnan(faces[1])
    return xs, zs, faces[0], faces[1], hit


def _probe_map(client: int, body: int, com_G: np.ndarray, R_GK: np.ndarray, q_GK, xs, zs,
               points_K: np.ndarray):
    """The same map as :func:`_ray_map`, from the narrow phase: per cell, a 0.4 mm column along
    y touches the object or not; each face is found by bisection of the column's end (to
    0.1 mm), so it is where a pad closing along y meets the collision shape, margin included."""
    y_lo, y_hi = float(points_K[:, 1].min()) - 0.005, float(points_K[:, 1].max()) + 0.005
    half = y_hi - y_lo
    shape = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=[0.0002, half, 0.0002],
                                    physicsClientId=client)
    probe = pb.createMultiBody(0.0, shape, -1, (com_G + [0.0, 0.0, 5.0]).tolist(), q_GK,
                               physicsClientId=client)
    ex, ey, ez = R_GK[:, 0], R_GK[:, 1], R_GK[:, 2]

    def touches(x: float, z: float, y_centre: float) -> bool:
        pos = com_G + x * ex + y_centre * ey + z * ez
        pb.resetBasePositionAndOrientation(probe, pos.tolist(), q_GK, physicsClientId=client)
        return bool(pb.getClosestPoints(body, probe, 0.0, physicsClientId=client))

    def face(x: float, z: float, sign: float) -> float:
        lo, hi = y_lo, y_hi            # the column's inner end: material beyond lo, none at hi
        if sign < 0:
            lo, hi = y_hi, y_lo
        while abs(hi - lo) > 1e-4:
            mid = (lo + hi) / 2.0
            if touches(x, z, mid + sign * half):
                lo = mid
            else:
                hi = mid
        return lo

    y_plus = np.full((len(xs), len(zs)), np.nan)
    y_minus = np.full((len(xs), len(zs)), np.nan)
    try:
        for i, x in enumerate(xs):
            for k, z in enumerate(zs):
                if touches(x, z, (y_lo + y_hi) / 2.0):
                    y_plus[i, k], y_minus[i, k] = face(x, z, 1.0), face(x, z, -1.0)
    finally:
        pb.removeBody(probe, physicsClientId=client)
    return y_plus, y_minus, ~np.isnan(y_plus)


def plan(client: int, body: int, com_G: np.ndarray, R_GK: np.ndarray, q_GK, points_K: np.ndarray,
         x_request_m: float, R_HK: np.ndarray, pad_half_m: float, max_opening_m: float,
         friction: float, table_K: np.ndarray | None = None, accept=None,
         turn_deg: float = 0.0, along_side: float | None = None,
         table_turn: list | None = None) -> GraspPlan:
    """The grasp centre near ``x_request_m`` along the long axis that the pads can hold
    (tacframe.sim.grasp.choose). ``q_GK``: R_GK as PyBullet's quaternion; ``points_K``: the
    collision points in K, which bound the map; ``friction``: μ between pad and object;
    ``table_K``: in contact, the point the object rests on; ``accept``: the feasibility check
    a section must pass (tacframe.sim.feasibility.feasible); ``turn_deg``: the turn to the target
    about the closing axis; ``along_side``: the air moving along the long axis, on that side of
    the centre of mass; ``table_turn``: in contact, where the table pushes as the object turns
    (tacframe.sim.grasp.choose)."""
    xs, zs, y_plus, y_minus, hit = _ray_map(client, body, com_G, R_GK, points_K.min(axis=0),
                                            points_K.max(axis=0))
    if rays_agree(xs, zs, hit, points_K) < RAYS_AGREE:
        y_plus, y_minus, hit = _probe_map(client, body, com_G, R_GK, q_GK, xs, zs, points_K)
    return choose(xs, zs, y_plus, y_minus, hit, x_request_m, R_HK, pad_half_m, max_opening_m,
                  friction, table_K, accept, turn_deg, along_side, table_turn)


def plan_in_world(world, hand_pos: np.ndarray, R_GH: np.ndarray, R_GO: np.ndarray,
                  along_side: float | None = None) -> tuple[np.ndarray, float]:
    """A URDF object's grasp centre in K and its section's width, planned on the object posed as
    it will be held in ``world`` (a PyBullet world); an object a pivot cannot turn is refused.
    ``along_side``: tacframe.sim.grasp.choose's."""
    from tacframe.sim.hand import PAD_FRICTION, PAD_HALF_M
    from tacframe_pybullet.world import quat
    c = world.client
    g = world.obj.geometry
    R_GK = R_GO @ world.R_KO.T
    com_G = hand_pos + np.array([0.0, 0.0, 0.6])     # clear of the hand and the table
    pb.resetBasePositionAndOrientation(world.obj.body, (com_G - R_GO @ g.com_B).tolist(),
                                       quat(R_GO), physicsClientId=c)
    points_K = (g.points_B - g.com_B) @ world.R_KO.T
    object_friction = pb.getDynamicsInfo(world.obj.body, -1, physicsClientId=c)[1]
    table_K, table_turn = (contact_table_K(points_K, R_GH, R_GK, world.turn_deg)
                           if world.scenario == "contact" else (None, None))
    chosen = plan(c, world.obj.body, com_G, R_GK, quat(R_GK), points_K,
                  world.grasp_x_m(g.size_m[0]), R_GH.T @ R_GK, PAD_HALF_M[0],
                  world.p["max_opening_mm"] / 1000.0, PAD_FRICTION * object_friction, table_K,
                  feasible(world, points_K, R_GK, R_GH, g.mass_kg, object_friction),
                  world.turn_deg, along_side, table_turn)
    world.grasp_plan = chosen
    check(world, chosen, points_K, R_GK, R_GH, g.mass_kg, object_friction)
    return chosen.centre_K, chosen.width_m
