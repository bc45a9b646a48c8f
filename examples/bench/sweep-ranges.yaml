# The robustness sweep's default ranges (tacframe bench sweep --ranges FILE): per episode each
# value is drawn uniformly from [LO, HI]. Copy this file, change what you need, leave out
# what you don't (it keeps its default); `--range KEY=LO,HI` overrides one on top.
# docs/findings.md, "The robustness sweep", and docs/simulation.md, "Objects", say what each one does.
ranges:
  object_size_scale: [0.9, 1.1]             # every dimension of the object
  object_mass_scale: [0.7, 1.3]             # its mass (the bottle's liquid too)
  object_friction_scale: [0.8, 1.2]         # its friction against the pads and the table
  grasp_offset_fraction: [0.15, 0.3]        # grasp to the model's centre of mass, of the length
  target_deg: [20, 40]                      # the in-hand rotation asked for, deg
  noise_mm: [0, 0.01]                       # tactile noise per displacement component, mm
  disturbance_std_n: [0, 0.05]              # a random force on the object each step, N
  object_com_shift_fraction: [-0.05, 0.05]  # true vs model centre of mass (+: away from the grasp)
  object_stiffness_scale: [0.7, 1.3]        # contact stiffness of a compliant object (the eraser)
  # The method's initial q, off by default: examples/bench/sweep-ranges-initial-q.yaml draws it.
  n_task_tilt_deg: [0, 0]                   # n_task_initial this far off its default, deg
  n_task_azimuth_deg: [0, 360]              # toward this azimuth about it, deg
  n_coor_theta1_deg: [0, 0]                 # n_coor_initial_deg's components, deg per cycle
  n_coor_theta2_deg: [0, 0]
  n_coor_theta3_deg: [0, 0]
