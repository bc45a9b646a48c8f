"""Synthetic marker fields with known answers (20 x 20 grid, 1.2 mm pitch)."""
import numpy as np

from tacframe import ArmPose, GripperState, TactileFrame

PITCH_MM = 1.2
_g = (np.arange(20) - 9.5) * PITCH_MM
_xx, _yy = np.meshgrid(_g, _g)
GRID = np.stack([_xx.ravel(), _yy.ravel(), np.zeros(400)], axis=1)   # row i = (i // 20, i % 20)


def frame(shear_mm=(0.0, 0.0), twist_rad=0.0, indent_mm=0.2, patch_radius_mm=None,
          centre_mm=(0.0, 0.0), sensor="s", index=0, valid=None, extra=None):
    """Markers inside the patch are indented by ``indent_mm`` and carry the shear plus a rigid
    twist about ``centre_mm``; markers outside carry nothing."""
    ref = GRID.copy()
    c = np.array([centre_mm[0], centre_mm[1], 0.0])
    r = ref - c
    inside = np.ones(400, bool) if patch_radius_mm is None else \
        np.hypot(r[:, 0], r[:, 1]) <= patch_radius_mm
    d = np.zeros((400, 3))
    d[inside, 0] = shear_mm[0] - twist_rad * r[inside, 1]
    d[inside, 1] = shear_mm[1] + twist_rad * r[inside, 0]
    d[inside, 2] = -indent_mm
    if extra is not None:
        d = d + extra
    v = np.ones(400, bool) if valid is None else valid
    return TactileFrame(sensor, index, index / 30.0, ref + d, d, v)


# Two fingers facing each other across the hand's y axis (the pivot axis):
# left sensor +z -> hand +y, right sensor +z -> hand -y.
R_LEFT = np.array([[1.0, 0, 0], [0, 0, 1], [0, -1, 0]])
R_RIGHT = np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]])


def obs_parts(t=0.0):
    return GripperState(40.0, 4.0, t), ArmPose(np.array([0, 0, 0.3]), np.eye(3), t)
