# The teacher of the paper: PPO with the 81-D privileged observation (orca-lerobot train-teacher).
# Departures from the paper's values and why: orca_lerobot/teacher/config.py.
#
# This is the +z specialist of the general task; configs/teacher_neg.yaml is its -z twin. With a
# random sign, PPO on this budget learned one direction only (-z at 7 RPM, +z 0.1 RPM after 37 min:
# runs/teacher_random_sign), so the shipped teacher is the pair, picked by the command's sign.
# It turns 1.15 rad/s for a 0.5 rad/s command. Fine-tuned from it with the speed term doubled at half
# its width (reward.scales: {mag: 60}, sigma_mag: 0.25, curriculum.iterations: 0, seed 7000), the
# learning curve's eval_omega_z_slow stayed at 0.99-1.12 rad/s over 14 min while the mean r_mag and
# r_dir per step fell (15.7 -> 11.9, 44 -> 34), so it was stopped. Continued with this file's reward
# (--init_from policies/teacher/pos, a 300-iteration critic warm-up, seed 7100), it went the other way
# within 6 min of the warm-up: 1.07 -> 1.25 rad/s for 0.5, the 65 mm column 4.2 -> 0.5 RPM.
#
# From scratch this file seldom finds the +z gait, and the shipped +z cannot be rebuilt from the
# repository: it is the first +z teacher (its actor kept in git at commit 84274b5, policies/teacher/)
# fine-tuned 100 min on this file from that run's checkpoint, whose critic is lost; from the actor
# alone with a fresh critic the 55 mm gait did not survive. So the weights in policies/teacher/pos
# are the artifact, and a run's checkpoint is what lets a later run continue it (runs/ is local
# state: keep it, or push it to the hub). The runs and their numbers:
# reports/teacher_neg_experiments.md ("The +z gait from scratch"). The rebuild tried there:
#   mkdir -p outputs/first_teacher && for f in config.json model.safetensors learning_curve.csv; do
#     git show 84274b5:policies/teacher/$f > outputs/first_teacher/$f; done
#   orca-lerobot train-teacher --config configs/teacher.yaml --init_from=outputs/first_teacher \
#     --run_dir=runs/teacher_pos_rebuilt --wall_minutes=36
actor: teacher
run_dir: runs/teacher_pos  # fine-tuned from the first +z teacher (a copy of runs/teacher)
sim:
  num_envs: 256
  cube_size_mm: 55
  cube_size_range_mm: [45, 65]  # drawn per env at each reset (the paper's cubes and all between)
  nthread: 1
  seed: 0
  task:
    max_step_rad: 0.3  # the hand's rate limit (OrcaHandConfig.max_step_rad), applied in training too
    latency_steps: 1  # readings 0-1 control step late, per episode
    command:
      random_sign: false
      direction: 1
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
