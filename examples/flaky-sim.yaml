# The air scenario with both tactile sensors degraded by the example third-party plugin
# (examples/third_party_plugin: 50 ms of extra latency and 10 % of markers dropped per frame).
world: {driver: pybullet, object: glue_bottle}
tactile:
  left:
    driver: flaky
    inner: {driver: pybullet, pad: left}
    latency_s: 0.05
    dropout_fraction: 0.1
    R_HC: [[1, 0, 0], [0, 0, -1], [0, 1, 0]]
  right:
    driver: flaky
    inner: {driver: pybullet, pad: right}
    latency_s: 0.05
    dropout_fraction: 0.1
    R_HC: [[1, 0, 0], [0, 0, 1], [0, -1, 0]]
gripper: {driver: pybullet}
arm: {driver: pybullet_floating}
pose: {driver: pybullet}
task: {scenario: air, target_deg: 30}
