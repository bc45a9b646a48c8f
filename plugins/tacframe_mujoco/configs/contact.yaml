# Reorientation against the table (METHOD.md, contact scenario) on the MuJoCo rig: the keys
# of examples/sim-contact.yaml, the drivers MuJoCo's (docs/simulation.md compares the engines).
# The object is grasped tilted, its far end resting on the table (world.contact_end: long);
# pushing against the table turns it about the pivot axis.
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
  scenario: contact
  ablation: CG
  target_deg: 30
safety:
  grip_force_n: [0.5, 20.0]
