"""The tiled pad face (world.pad_face_tiles, 4 by default): compliant tiles that spread a facet's
load over the pad as the gel does, and friction anchors that keep the compliant contact from
creeping; 0 is one rigid box."""
import math

import numpy as np
import pybullet as pb
import pybullet_data
import pytest

from tacframe.geometry import rotvec_from_matrix
from tacframe.sim.hand import PAD_HALF_M

# A development blob (random_urdfs 069, as the object bench draws it) whose facet meets the
# rigid box at one corner point of each pad.
BLOB = [f"world.object={pybullet_data.getDataPath()}/random_urdfs/069/069.urdf",
        "world.object_length_mm=123.4", "world.object_mass_kg=0.0621"]


def settled_touches(r):
    """Per pad after 0.5 s at 10 N: points, the force centre's distance from the pad's edge (mm)
    and the shear against the normal load, from what the tactile drivers feed the gels."""
    r.get("gripper").set_force(10.0)
    r.world.advance(0.5)
    out = []
    for _, sensor in r.tactile():
        o_C, R = r.world.pad_pose(sensor.side)
        x_mm, force_n, _ = sensor.contacts_C(o_C, R @ sensor.R_HC)
        fn = -force_n[:, 2]
        centre = (fn @ x_mm) / fn.sum()
        out.append((len(fn), 1000.0 * PAD_HALF_M[0] - float(np.abs(centre).max()),
                    float(np.hypot(*force_n[:, :2].sum(0)) / fn.sum())))
    return out


def test_a_tiled_face_spreads_a_facets_load_that_the_rigid_box_takes_on_a_corner(rig):
    for points, rim_mm, shear in settled_touches(rig("air", *BLOB, "world.pad_face_tiles=0")):
        assert points == 1 and rim_mm < 1.5 and shear > 0.5
    for points, rim_mm, shear in settled_touches(rig("air", *BLOB, "world.pad_face_tiles=4")):
        assert points >= 8 and rim_mm > 3.0 and shear < 0.5


def test_the_tiles_cover_the_face_each_with_its_share_of_the_gels_stiffness(rig):
    from tacframe_pybullet.world import pad_tiles
    halves, centres, tile_k = pad_tiles(4)
    assert len(centres) == 16 and halves[0] == pytest.approx([0.003, PAD_HALF_M[1], 0.003])
    assert tile_k * 16 == pytest.approx(40_000.0)        # the gel's 40 N/mm over the face
    w = rig("air", "world.object=stapler").world                   # the default face
    for side in (0, 1):
        info = pb.getDynamicsInfo(w.hand, side, physicsClientId=w.client)
        assert info[9] == pytest.approx(tile_k) and info[8] > 0.0      # stiffness, damping
        # PyBullet's compound shape keeps at most 16 children: all of them, over the whole face
        shapes = pb.getCollisionShapeData(w.hand, side, physicsClientId=w.client)
        xz = np.array([d[5] for d in shapes])[:, [0, 2]]
        assert len(shapes) == 16 and np.abs(xz).max(axis=0) == pytest.approx([0.009, 0.009])


def test_the_tiled_face_holds_an_object_at_rest_without_creeping(rig):
    """The stapler at 10 N, near its breakaway grip: compliant tiles without anchors let it
    turn 0.6° in 3 s; anchored, 0.001°."""
    r = rig("air", "world.object=stapler", "world.pad_face_tiles=4")
    w = r.world
    r.get("gripper").set_force(10.0)
    w.advance(0.5)
    R0 = w.hand_pose()[1].T @ w.object_pose()[1]
    w.advance(2.0)
    R = w.hand_pose()[1].T @ w.object_pose()[1]
    assert math.degrees(np.linalg.norm(rotvec_from_matrix(R @ R0.T))) < 0.05
    assert all(w.pad_normal_force(side) == pytest.approx(10.0, rel=0.05) for side in (0, 1))
