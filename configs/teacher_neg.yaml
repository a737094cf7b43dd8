# The teacher of the paper: PPO with the 81-D privileged observation (orca-lerobot train-teacher).
# Departures from the paper's values and why: orca_lerobot/teacher/config.py.
#
# The -z specialist of the general task; configs/teacher.yaml is its +z twin (with a random sign,
# PPO on this budget learned one direction only, so the shipped teacher is the pair, picked by the
# command's sign). The -z shipped until 2026-12-21 (a thumb gait) is seed 8000 of this file, 48.5
# min in two chunks. Every -z run of it plateaus at 4-7 RPM on the curve: what was tried, with its
# runs and numbers, is in reports/teacher_neg_experiments.md. The shipped -z, a finger gait, is
# configs/teacher_neg_fingers.yaml: this file with the thumb held and a finger-sweep term.
actor: teacher
run_dir: runs/teacher_neg
sim:
  num_envs: 256
  cube_size_mm: 55
  cube_size_range_mm: [45, 65]  # drawn per env at each reset (the paper's cubes and all between)
  nthread: 1
  seed: 8000  # the -z shipped before (above)
  task:
    max_step_rad: 0.3  # the hand's rate limit (OrcaHandConfig.max_step_rad), applied in training too
    latency_steps: 1  # readings 0-1 control step late, per episode
    command:
      random_sign: false
      direction: -1
      speed_range: [0.5, 1.5]
      resample_prob: 0.3  # a third of the episodes change speed once: follow the command, not a habit
    push:
      prob: 0.01  # about one push per 5 s (HORA, LEAP hand sim)
    # Curriculum (2-CPU budget): only the direction term is at the paper's weight from the start;
    # the "holding" rewards (position, speed magnitude) and every regularizer ramp in linearly over
    # the first `iterations`, so that turning the cube, not holding it still, is the first optimum.
    # (Measured here: eval RPM 1.0 after 13 min this way, <= 0.34 with the other curricula tried.)
    curriculum:
      iterations: 1000
      terms: [pos, mag, smooth, vel, act, rate]
checkpoint_minutes: 3.0
eval_interval: 50
action_scale: null
