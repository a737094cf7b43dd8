# Proprio-PPO baseline: the actor sees joint sensors (position, velocity), previous action and
# command, and the goal; no object state. Critic as the teacher's (privileged). Same budget rules.
actor: proprio
run_dir: runs/proprio_ppo
sim:
  num_envs: 256
  cube_size_mm: 55
  nthread: 1
  seed: 1
  task:
    command:
      random_sign: false  # as the teacher's (configs/teacher.yaml)
checkpoint_minutes: 3.0
eval_interval: 50
# the teacher's curriculum (configs/teacher.yaml), so all three PPO policies train under one rule
ramp_iterations: 1000
ramp_terms: [pos, mag, smooth, vel, act, rate]
action_scale: null
