# The robustness sweep with the method's initial q drawn, to measure what the online adjustment
# is worth: `tacframe bench sweep --ranges examples/bench/sweep-ranges-initial-q.yaml
# --groups CG,NOA`. The other ranges keep their defaults (sweep-ranges.yaml).
ranges:
  n_task_tilt_deg: [0, 30]      # contact: n_task_initial anywhere in a 30° cone about straight down
  n_coor_theta1_deg: [-0.5, 0.5]  # air: each component of n_coor_initial_deg, deg per cycle
  n_coor_theta2_deg: [-0.5, 0.5]  # (±15°/s at 30 Hz; the per-cycle limit is 3°)
  n_coor_theta3_deg: [-0.5, 0.5]
