# One DAgger round: the student acts, the teacher labels every step (``action`` is the teacher's),
# and with probability beta the teacher's action is executed instead of the student's.
#   orca-lerobot collect --config datasets/recipes/dagger_round.yaml \
#     --actor=policies/pt_joint --root=outputs/datasets/orca_dagger_r1 --repo_id=local/orca_dagger_r1
# then merge the rounds:
#   orca-lerobot aggregate-datasets outputs/datasets/orca_teacher_55mm outputs/datasets/orca_dagger_r1 \
#     --out outputs/datasets/orca_dagger_agg1 --repo-id local/orca_dagger_agg1
# Every key is a field of orca_lerobot.rollout.collect.CollectConfig (sim: SimConfig).
actor: policies/pt_joint  # the student (a LeRobot pretrained_model folder of type pt)
labeler: policies/teacher
beta: 0.5  # lower it round after round as the student improves
episodes: 128
repo_id: local/orca_dagger_r1
root: outputs/datasets/orca_dagger_r1
overwrite: false
min_episode_steps: 20
progress: true
torch_threads: 1
sim:
  num_envs: 64
  cube_size_mm: 55
  nthread: 0
  seed: 1000  # not the teacher round's seed: other cubes, physics and sensor draws
