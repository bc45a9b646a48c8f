# Reorientation in the air (METHOD.md, air scenario) on the PyBullet rig.
# The object is grasped off its centre of mass with its long axis horizontal; gravity turns it
# about the pivot axis when the grip allows. `make run` runs this with the glue bottle.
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
  scenario: air
  ablation: CG
  target_deg: 30
safety:
  grip_force_n: [0.5, 20.0]
