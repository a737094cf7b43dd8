# Extero-PPO baseline: proprioception plus the object pose as a camera pipeline gives it (noise,
# 2 control steps of latency, 10% lost frames: orca_lerobot/teacher/vecenv.py CameraPoseModel).
actor: extero
run_dir: runs/extero_ppo
sim:
  num_envs: 256
  cube_size_mm: 55
  nthread: 1
  seed: 2
  task:
    command:
      random_sign: false  # as the teacher's (configs/teacher.yaml)
checkpoint_minutes: 3.0
eval_interval: 50
# the teacher's curriculum (configs/teacher.yaml), so all three PPO policies train under one rule
ramp_iterations: 1000
ramp_terms: [pos, mag, smooth, vel, act, rate]
action_scale: null
