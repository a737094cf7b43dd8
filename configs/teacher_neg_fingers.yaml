# The teacher of the paper: PPO with the 81-D privileged observation (orca-lerobot train-teacher).
# Departures from the paper's values and why: orca_lerobot/teacher/config.py.
#
# The shipped -z specialist: a finger gait. configs/teacher_neg.yaml (the same task) settles on a
# thumb gait that the palm and tower drag cap at 4-7 RPM; here the thumb is held at home
# (teacher/joint_lock.py) while a training-only term pays the fingers for sweeping the cube along
# the command (teacher/finger_sweep.py, faded out over iterations 600-900), and released at
# iteration 826 with a narrow exploration std (0.1) from home. The shipped -z is seed 8000 of this
# file, 83.1 min in five chunks (runs/teacher_neg_fingers; the first chunk, iterations 0-357, ran
# with lock_iterations 600, the same schedule up to there). What was tried and measured:
# reports/teacher_neg_experiments.md.
actor: teacher
run_dir: runs/teacher_neg_fingers
sim:
  num_envs: 256
  cube_size_mm: 55
  cube_size_range_mm: [45, 65]  # drawn per env at each reset (the paper's cubes and all between)
  nthread: 1
  seed: 8000  # the shipped -z (above); seed 9000 found no finger gait in 30 min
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
lock_joints: [thumb_abd, thumb_mcp, thumb_pip, thumb_dip]
lock_iterations: 826
lock_release_std: 0.1
finger_sweep:
  weight: 10.0
  fade_start: 600
  fade_end: 900
