# DAgger round 1 of `orca-lerobot distill --config configs/distill/pt_joint.yaml` (issue 14).
# Round 1: the round-0 student acts; the teacher labels every frame, and its action is executed
# with probability beta (half the steps: the student still drops the cube often).
# The task is the teacher's training distribution (configs/teacher.yaml's sim block), with commands
# of both signs: cubes 45-65 mm, 0.5-1.5 rad/s, rate limit, latency, pushes, all randomization and
# the sensor models on.
# Every key is a field of orca_lerobot.rollout.collect.CollectConfig (sim: SimConfig). distill sets
# actor, labeler, root and repo_id itself (the values below are what it sets with the default
# --out_dir, so that `orca-lerobot collect --config` on this file alone makes the same round).
actor: outputs/distill/pt_joint/students/round0/checkpoints/last/pretrained_model
labeler: policies/teacher
beta: 0.5
episodes: 128
repo_id: local/distill_pt_joint_round1
root: outputs/distill/pt_joint/datasets/round1
overwrite: false
min_episode_steps: 20  # an early drop shorter than 1 s is not written
progress: true
torch_threads: 1
sim:
  num_envs: 64
  cube_size_mm: 55
  cube_size_range_mm: [45, 65]  # drawn per env at each reset, as the teacher trained
  nthread: 0  # every available core
  seed: 3000  # each round its own draws; none of them evaluation seeds (12345 + trial)
  task:
    max_step_rad: 0.3  # the hand's rate limit
    latency_steps: 1  # readings 0-1 control step late, per episode
    command:
      random_sign: true  # both directions (the pair teacher labels each with its specialist)
      speed_range: [0.5, 1.5]
      resample_prob: 0.3  # a third of the episodes change command once
    push:
      prob: 0.01  # about one push per 5 s
  randomization:
    enabled: true  # friction, masses, gains, damping, cube friction and mass (sim/randomize.py)
