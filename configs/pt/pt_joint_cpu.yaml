# PT-Joint on a 2-core CPU budget (orca-lerobot train-pt --config_path=configs/pt/pt_joint_cpu.yaml).
# Departures from the paper (batch 256, lr 1e-5, 6000 steps) and why:
#  - lr 1e-4: ten times the paper's, because the budget allows about a tenth of its sample passes;
#  - steps 1500: 384k samples, a few minutes on 2 cores (scripts/bench_pt.py);
#  - use_amp: bf16 autocast, which the CPU's AMX runs several times faster than fp32.
dataset:
  repo_id: local/orca_teacher_55mm
  root: outputs/datasets/orca_teacher_55mm
policy:
  type: pt
  sensor_source: joint
  optimizer_lr: 1.0e-4
  use_amp: true
  device: cpu
  push_to_hub: false
batch_size: 256
steps: 1500
output_dir: outputs/train/pt_joint_cpu
job_name: pt_joint_cpu
log_freq: 25
save_freq: 500
num_workers: 0
wandb:
  enable: false
