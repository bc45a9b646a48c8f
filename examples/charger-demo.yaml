# The paper's demonstration, as far as tacframe goes today: a charger whose cable pulls on it is
# reoriented in the air until it is parallel to the fingers, then further against an obstacle of
# unknown shape and position (the controller is not told where it is). The insertion into a
# charging pad is its own example, examples/sim-insert.yaml: after these two reorientations the
# charger's pose varies by seed, and a socket placed for one pose misses the others.
world:
  driver: pybullet
  object: charger          # its cable: a spring-damper to an anchor on the table
  # Grasped 40 % of its length off its centre of mass: the 50 g charger is short, and at the
  # default 25 % gravity's torque about the grasp beats the pads' torsional friction only at a
  # grip so light that the grasp lets it slide out at the same moment. The longer lever gives
  # 1.6 times the torque per newton of weight. The swing reaches its target in 4 of 5 seeds
  # at the converged physics step (1/960 s); the press in 1 of 5 (docs/findings.md).
  grasp_offset_fraction: 0.4
  obstacles:
    # A pillar under the charger's short (-x) side: pressing that end up turns it further the
    # commanded way. (Under the long side it turns back; lower, the hand does not reach it
    # before the stall window ends; both measured.)
    - {size_m: [0.06, 0.10, 0.25], position_m: [-0.03, 0.0, 0.125], friction: 0.8}
tactile:
  left:  {driver: pybullet, pad: left,  R_HC: [[1, 0, 0], [0, 0, -1], [0, 1, 0]]}
  right: {driver: pybullet, pad: right, R_HC: [[1, 0, 0], [0, 0, 1], [0, -1, 0]]}
gripper: {driver: pybullet}
arm: {driver: pybullet_floating}
pose: {driver: pybullet}
task:
  ablation: CG
  phases:
    - {name: swing, scenario: air, target_deg: 30}
    - {name: press, scenario: contact, target_deg: 20}
safety:
  grip_force_n: [0.5, 20.0]
