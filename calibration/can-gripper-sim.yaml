# Force-to-torque calibration of a CiA 402 gripper (here: tacframe's simulated device).
# F [N] = k * T [per mille of 0x6076] + F0, fitted from a load cell between the fingers.
# The opening is a line in the encoder counts of 0x6064.
model: tacframe sim-gripper (CiA 402, profile torque)
date: 2026-12-13
force_fit: {k_n_per_permille: 0.02, f0_n: 0.0}
opening_fit: {mm_per_count: 0.01, offset_mm: 0.0}
procedure: >-
  Close on a load cell at target torques from 50 to 900 per mille in steps of 50, wait 1 s at
  each, record the load cell's force, fit F = k T + F0 by least squares. Open to the end stops
  and measure the opening with calipers at two positions for the opening fit.
