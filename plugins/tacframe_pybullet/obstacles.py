"""The obstacles (tacframe.sim.obstacles) as fixed PyBullet bodies."""
from __future__ import annotations

from tacframe.errors import ConfigError
from tacframe.sim.obstacles import GREY, Obstacle


def _primitive(pb, client, geom: int, q, ob: Obstacle, **size) -> int:
    col = pb.createCollisionShape(geom, physicsClientId=client, **size)
    # PyBullet calls a cylinder's length `height` in a collision shape, `length` in a visual one.
    vis = pb.createVisualShape(geom, rgbaColor=GREY, physicsClientId=client,
                               **{("length" if k == "height" else k): v for k, v in size.items()})
    return pb.createMultiBody(0, col, vis, ob.position_m, q, physicsClientId=client)


_BUILDERS = {
    "box": lambda pb, c, q, ob: _primitive(pb, c, pb.GEOM_BOX, q, ob,
                                           halfExtents=[x / 2 for x in ob.dims["size_m"]]),
    "cylinder": lambda pb, c, q, ob: _primitive(pb, c, pb.GEOM_CYLINDER, q, ob,
                                                radius=ob.dims["radius_m"],
                                                height=ob.dims["length_m"]),
    "sphere": lambda pb, c, q, ob: _primitive(pb, c, pb.GEOM_SPHERE, q, ob,
                                              radius=ob.dims["radius_m"]),
    "urdf": lambda pb, c, q, ob: pb.loadURDF(ob.dims["path"], ob.position_m, q,
                                             useFixedBase=True, globalScaling=ob.dims["scale"],
                                             physicsClientId=c),
}


def build(client: int, ob: Obstacle, key: str) -> int:
    """The fixed body for one obstacle, with its friction."""
    import pybullet as pb
    q = pb.getQuaternionFromEuler(ob.rpy_rad)
    try:
        body = _BUILDERS[ob.shape](pb, client, q, ob)
    except pb.error as exc:
        raise ConfigError(f"PyBullet could not make the {ob.shape}: {exc}", key=key) from None
    pb.changeDynamics(body, -1, lateralFriction=ob.friction, physicsClientId=client)
    return body
