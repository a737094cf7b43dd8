# lerobot-train --config_path=configs/pt/pt_motor_w6.yaml   (or: orca-lerobot train-pt --config_path=...)
# The paper's student training: batch 256, lr 1e-5, weight decay 0.01, 6000 steps.
dataset:
  repo_id: local/orca_teacher_55mm
  root: outputs/datasets/orca_teacher_55mm
policy:
  type: pt
  sensor_source: motor
  encoder: transformer
  n_obs_steps: 6
  reconstruction: true
  device: cpu
  push_to_hub: false
batch_size: 256
steps: 6000
output_dir: outputs/train/pt_motor_w6
job_name: pt_motor_w6
log_freq: 50
save_freq: 1000
num_workers: 0
wandb:
  enable: false
