"""The grasp planner's MuJoCo half: the face map from ray tests along the closing axis against
the object's geoms alone (its geom group), from which tacframe.sim.grasp chooses the centre and
tacframe.sim.feasibility checks it. The object's pieces are convex (urdf_object.py), so a ray
meets each piece where a pad closing along y meets it."""
from __future__ import annotations

import mujoco
import numpy as np

from tacframe.sim.feasibility import check, feasible
from tacframe.sim.facemap import MAP_PITCH_M
from tacframe.sim.grasp import choose, contact_table_K
from tacframe.sim.hand import PAD_FRICTION, PAD_HALF_M
from tacframe_mujoco import scene


def face_map(model, data, com_G: np.ndarray, R_GK: np.ndarray, lo_K: np.ndarray,
             hi_K: np.ndarray):
    """(xs, zs, y_plus, y_minus, hit) over a grid in K's x-z plane: the first material seen from
    +y and from -y (in K, from the centre of mass), NaN where a ray misses."""
    reach = float(np.max(np.abs(np.concatenate([lo_K, hi_K])))) + 0.05
    xs = np.arange(lo_K[0] - MAP_PITCH_M, hi_K[0] + MAP_PITCH_M, MAP_PITCH_M)
    zs = np.arange(lo_K[2] - MAP_PITCH_M, hi_K[2] + MAP_PITCH_M, MAP_PITCH_M)
    ey = R_GK[:, 1]
    X, Z = np.meshgrid(xs, zs, indexing="ij")
    cells = np.stack([X.ravel(), np.zeros(X.size), Z.ravel()], axis=1)
    # R_GK times each cell, one matrix-vector product a cell as R_GK @ cell would be.
    on_plane = com_G + np.matmul(R_GK, cells[:, :, None])[:, :, 0]
    faces = []
    geom = np.zeros(1, dtype=np.int32)
    for sign in (1.0, -1.0):
        direction = -sign * ey
        dist = np.array([mujoco.mj_ray(model, data, start, direction, scene.OBJECT_GROUP_MASK,
                                       1, -1, geom)
                         for start in on_plane + sign * reach * ey])
        y = np.where(dist >= 0, sign * (reach - dist), np.nan)
        faces.append(y.reshape(X.shape))
    hit = ~np.isnan(faces[0]) & ~np.isnan(faces[1])
    return xs, zs, faces[0], faces[1], hit


def plan_in_world(world, hand_pos: np.ndarray, R_GH: np.ndarray, R_GO: np.ndarray,
                  along_side: float | None = None) -> tuple[np.ndarray, float]:
    """A URDF object's grasp centre in K and its section's width, planned on the object posed as
    it will be held; an object a pivot cannot turn is refused. ``along_side``:
    tacframe.sim.grasp.choose's."""
    g = world.geometry
    R_GK = R_GO @ world.R_KO.T
    com_G = hand_pos.copy()
    world._set_object(com_G, R_GO)
    mujoco.mj_kinematics(world.model, world.data)
    points_K = (g.points_B - g.com_B) @ world.R_KO.T
    xs, zs, y_plus, y_minus, hit = face_map(world.model, world.data, com_G, R_GK,
                                            points_K.min(axis=0), points_K.max(axis=0))
    table_K, table_turn = (contact_table_K(points_K, R_GH, R_GK, world.turn_deg)
                           if world.scenario == "contact" else (None, None))
    chosen = choose(xs, zs, y_plus, y_minus, hit, world.grasp_x_m(g.size_m[0]), R_GH.T @ R_GK,
                    PAD_HALF_M[0], world.p["max_opening_mm"] / 1000.0,
                    PAD_FRICTION * world.object_friction, table_K,
                    feasible(world, points_K, R_GK, R_GH, g.mass_kg, world.object_friction),
                    world.turn_deg, along_side, table_turn)
    world.grasp_plan = chosen
    check(world, chosen, points_K, R_GK, R_GH, g.mass_kg, world.object_friction)
    return chosen.centre_K, chosen.width_m
