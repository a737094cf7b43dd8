# Distillation data: the teacher acts and labels itself on the 55 mm cube.
#   orca-lerobot collect --config datasets/recipes/teacher_55mm.yaml
# Every key is a field of orca_lerobot.rollout.collect.CollectConfig (sim: SimConfig); --key=value overrides.
# 256 episodes of 32 s at 20 Hz: about 164k frames (2.3 h), privileged keys included.
actor: policies/teacher
labeler: null  # the actor labels itself
beta: 0.0
episodes: 256
repo_id: local/orca_teacher_55mm
root: outputs/datasets/orca_teacher_55mm
overwrite: false
min_episode_steps: 20  # an early drop shorter than 1 s is not written
progress: true
torch_threads: 1
sim:
  num_envs: 64
  cube_size_mm: 55
  nthread: 0  # every available core
  seed: 0
