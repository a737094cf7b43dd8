# The 2-core CPU budget of every PT variant (scripts/train_students.py, make students):
#   orca-lerobot train-pt --config_path=configs/pt/<name>.yaml  plus these values as flags.
# Only how long and how fast a variant trains; what the variant is lives in configs/pt/<name>.yaml.
# Departures from the paper (batch 256, lr 1e-5, 6000 steps) and why:
#  - lr 1e-4: ten times the paper's, because the budget allows about a tenth of its sample passes;
#  - steps 1500: 384k samples, a few minutes on 2 cores (scripts/bench_pt.py);
#  - use_amp: bf16 autocast, which the CPU's AMX runs several times faster than fp32.
steps: 1500
batch_size: 256
log_freq: 25
save_freq: 500
policy:
  optimizer_lr: 1.0e-4
  use_amp: true
