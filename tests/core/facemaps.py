"""Face maps drawn by hand for the engine-free grasp planner's tests (tacframe.sim.grasp): an
object's +y and -y faces over its x-z plane, and the planner run on one."""
import numpy as np

from tacframe.sim.facemap import MAP_PITCH_M
from tacframe.sim.grasp import choose

PAD_HALF_M = 0.012
OPENING_M = 0.11


def face_map(y_plus_fn, y_minus_fn, length_m=0.12, height_m=0.04):
    """A face map over an object ``length_m`` long and ``height_m`` high in K's x-z plane."""
    xs = np.arange(-length_m / 2, length_m / 2 + 1e-9, MAP_PITCH_M)
    zs = np.arange(-height_m / 2, height_m / 2 + 1e-9, MAP_PITCH_M)
    X, Z = np.meshgrid(xs, zs, indexing="ij")
    y_plus, y_minus = y_plus_fn(X, Z), y_minus_fn(X, Z)
    return xs, zs, y_plus, y_minus, np.ones(X.shape, bool)


def choose_on(m, friction, x_request_m=0.0, table_K=None):
    return choose(*m, x_request_m, np.eye(3), PAD_HALF_M, OPENING_M, friction, table_K)


# In contact, a point the object rests on far along -x: every section's table lever is long.
TABLE_K = np.array([-0.2, 0.0, -0.05])


def ridges(z_minus_fn):
    """Two rounded ridges, 20 mm apart: the +y face's along z = 0, the -y face's along
    z = ``z_minus_fn``(x); each falls 2 mm (BEARING_DEPTH_M) 10 mm either side of its crest."""
    return face_map(lambda X, Z: 0.01 - 20.0 * Z ** 2,
                    lambda X, Z: -0.01 + 20.0 * (Z - z_minus_fn(X)) ** 2)
