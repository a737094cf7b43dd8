# DAgger for PT-Joint over the whole task (issue 14): orca-lerobot distill --config configs/distill/pt_joint.yaml
# Every key is a field of orca_lerobot.student.distill.DistillConfig; --key=value overrides it.
# Round 0: the teacher acts and labels; round k >= 1: the round k-1 student acts with probability
# 1 - beta_k (beta in each recipe), the teacher labels every frame; after each round the rounds so
# far are aggregated into one LeRobot dataset and train-pt trains the round's student on it.
# Killed, the same command resumes at the first unfinished phase (out_dir/state.json).
teacher: policies/teacher  # the direction pair (orca_rsl_rl_pair) once shipped: each env its sign's specialist
recipes:  # one collect recipe per round
  - datasets/recipes/distill_round0.yaml
  - datasets/recipes/distill_round1.yaml
  - datasets/recipes/distill_round2.yaml
student: configs/pt/pt_joint.yaml  # the variant (its single definition)
budget: configs/pt/budgets/cpu.yaml  # the 2-core budget (steps, batch, lr, bf16), as for every variant
train_args: []
# Each round's student is trained from scratch on the aggregate, not fine-tuned from the previous one:
#  - it is then plain behaviour cloning on the round's data, so the students of successive rounds
#    differ only in their data, which is what the DAgger measurement (BC only vs each round) asks;
#  - its normalization statistics come from the aggregate (train-pt fine-tuning keeps the previous
#    processors' statistics, those of round 0 alone);
#  - on this budget it costs a few minutes a round, little beside the round's collection.
seed: 0  # train-pt's seed of the student that acts in the next round
# Every round's student again at these training seeds, on the same data (students/round<k>_s<j>;
# they never act): without them a round's effect is not told from a seed's (scripts/eval_dagger.py).
# Measured: seeds alone move a target cell's mean by 1.3-4.3 RPM (sd over 3 seeds, reports/dagger.md).
extra_seeds: [1, 2]
out_dir: outputs/distill/pt_joint
repo_id: local/distill_pt_joint
episodes: null  # null: each recipe's own
episode_seconds: null
num_envs: null
nthread: null
progress: true
