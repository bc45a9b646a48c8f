"""The simulated hand, as every engine builds it.

The hand frame H has its origin at the grasp centre between the pads; the fingers close along
H's y axis (the pivot axis), x is along the object's long axis at the start and z is "up" at the
start. Each pad is a box whose inner face is its link's origin, on a prismatic joint along ±y_H
(the opening's half, 0 closed). The palm carries no collision shape: it is not an obstacle in
these scenes. ``docs/simulation.md`` has why each value is what it is.
"""
from __future__ import annotations

import numpy as np

PAD_HALF_M = (0.012, 0.004, 0.012)     # x (along the object), y (thickness), z
PAD_MASS_KG = 0.05
# A pad's force drive stops pushing this close to its closed end: closed on nothing, it does not
# push on against the stop.
PAD_TRAVEL_END_M = 0.0005
PAD_FRICTION = 1.0
# Torsional friction of the gel patch around each contact point, as a length: (2/3) a for a
# uniformly loaded patch of radius a = 4.5 mm (the soft gel conforming to a curved surface at a
# few newtons; the tactile model's contact_radius_mm grows the patch to the same size). The
# engines scale it by the object's friction.
PAD_SPIN_M = 0.003
PALM_MASS_KG = 1.0
HAND_START_M = (0.0, 0.0, 0.3)
LEFT, RIGHT = 0, 1                      # the pads: left at +y_H, right at -y_H
SIDES = {"left": LEFT, "right": RIGHT}
SIGN = {LEFT: 1.0, RIGHT: -1.0}

# Sensor frame C of each pad in the hand frame: x_C = x_H, z_C toward the object, y_C = z_C × x_C.
R_HC = {LEFT: np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]]),
        RIGHT: np.array([[1.0, 0, 0], [0, 0, 1], [0, -1, 0]])}
