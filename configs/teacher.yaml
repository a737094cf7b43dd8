# The teacher of the paper: PPO with the 81-D privileged observation (orca-lerobot train-teacher).
# Departures from the paper's values and why: orca_lerobot/teacher/config.py.
actor: teacher
run_dir: runs/teacher
sim:
  num_envs: 256
  cube_size_mm: 55
  nthread: 1
  seed: 0
  # The commanded speed is sampled per episode (0.5-1.5 rad/s) about +z, the protocol's direction.
  # With a random sign too, PPO on this budget learned one direction only (-z at 7 RPM, +z 0.1 RPM
  # after 37 min: runs/teacher_random_sign); with the sign fixed, +z reached 7.5 RPM in 3.5 min.
  task:
    command:
      random_sign: false
checkpoint_minutes: 3.0
eval_interval: 50
# Curriculum (2-CPU budget): only the direction term is at the paper's weight from the start; the
# "holding" rewards (position, speed magnitude) and every regularizer ramp in linearly over
# ramp_iterations, so that turning the cube, not holding it still, is the first optimum.
# (Measured here: eval RPM 1.0 after 13 min this way, <= 0.34 with the other curricula tried.)
ramp_iterations: 1000
ramp_terms: [pos, mag, smooth, vel, act, rate]
action_scale: null
