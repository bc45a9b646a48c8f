# Reorientation in the air (METHOD.md, air scenario) on the MuJoCo rig: the keys of
# examples/sim-air.yaml, the drivers MuJoCo's (docs/simulation.md compares the engines).
# The object is grasped off its centre of mass with its long axis horizontal; gravity turns it
# about the pivot axis when the grip allows.
world:
  driver: mujoco
  object: glue_bottle
tactile:
  left:
    driver: mujoco
    pad: left
    # Sensor-to-hand rotation R_HC from the mounting calibration (calibration/README.md).
    R_HC: [[1, 0, 0], [0, 0, -1], [0, 1, 0]]
  right:
    driver: mujoco
    pad: right
    R_HC: [[1, 0, 0], [0, 0, 1], [0, -1, 0]]
gripper: {driver: mujoco}
arm: {driver: mujoco_floating}
pose: {driver: mujoco}
task:
  scenario: air
  ablation: CG
  target_deg: 30
safety:
  grip_force_n: [0.5, 20.0]
