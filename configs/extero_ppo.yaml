# Extero-PPO baseline: proprioception plus the object pose as a camera pipeline gives it (noise,
# 2 control steps of latency, 10% lost frames: orca_lerobot/teacher/vecenv.py CameraPoseModel).
# Continued 29 min more to the +z teacher's 134, the validation trials kept this file's 105-min
# actor as the shipped one: reports/baseline_budget/README.md (the commands).
actor: extero
run_dir: runs/extero_ppo_general  # fine-tuned from the first-task Extero-PPO, as the +z teacher was
sim:
  num_envs: 256
  cube_size_mm: 55
  cube_size_range_mm: [45, 65]  # the teacher's task (configs/teacher.yaml), so Table I compares like with like
  nthread: 1
  seed: 2
  task:
    max_step_rad: 0.3
    latency_steps: 1
    command:
      random_sign: false
      direction: 1
      speed_range: [0.5, 1.5]
      resample_prob: 0.3
    push:
      prob: 0.01
    # the teacher's curriculum (configs/teacher.yaml), so all three PPO policies train under one rule
    curriculum:
      iterations: 1000
      terms: [pos, mag, smooth, vel, act, rate]
checkpoint_minutes: 3.0
eval_interval: 50
action_scale: null
