# Reorientation against the table (METHOD.md, contact scenario) on the PyBullet rig.
# The object is grasped tilted, its far end resting on the table (world.contact_end: long);
# pushing against the table turns it about the pivot axis.
world:
  driver: pybullet
  object: glue_bottle
tactile:
  left:
    driver: pybullet
    pad: left
    # Sensor-to-hand rotation R_HC from the mounting calibration (calibration/README.md).
    R_HC: [[1, 0, 0], [0, 0, -1], [0, 1, 0]]
  right:
    driver: pybullet
    pad: right
    R_HC: [[1, 0, 0], [0, 0, 1], [0, -1, 0]]
gripper: {driver: pybullet}
arm: {driver: pybullet_floating}
pose: {driver: pybullet}
task:
  scenario: contact
  ablation: CG
  target_deg: 30
safety:
  grip_force_n: [0.5, 20.0]
