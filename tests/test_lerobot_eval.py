"""lerobot-eval runs a pt policy on --env.type=orca_cube unchanged, and the paper's metrics are logged."""

import json
import subprocess
import sys
from pathlib import Path


def test_lerobot_eval_on_orca_cube_with_a_pt_policy(tiny_dataset, tmp_path):
    from orca_lerobot.student.train import main as train_pt

    train_pt(
        [
            "--policy.type=pt",
            "--dataset.repo_id=local/tiny",
            f"--dataset.root={tiny_dataset['root']}",
            "--steps=2",
            "--batch_size=8",
            f"--output_dir={tmp_path / 'pt'}",
            "--policy.device=cpu",
            "--wandb.enable=false",
            "--save_freq=2",
            "--policy.n_obs_steps=3",
        ]
    )
    policy = tmp_path / "pt" / "checkpoints" / "last" / "pretrained_model"
    log = tmp_path / "orca_metrics.jsonl"
    cmd = [
        str(Path(sys.executable).parent / "lerobot-eval"),
        f"--policy.path={policy}",
        "--env.type=orca_cube",
        "--env.episode_seconds=1.5",
        f"--env.metrics_log={log}",
        "--eval.n_episodes=2",
        "--eval.batch_size=2",
        f"--output_dir={tmp_path / 'eval'}",
        "--policy.device=cpu",
    ]
    r = subprocess.run(
        cmd,
        capture_output=True,
        text=True,
        timeout=300,
        env={"HF_HUB_OFFLINE": "1", "OMP_NUM_THREADS": "1", "PATH": "/usr/bin:/bin"},
    )
    assert r.returncode == 0, r.stderr[-3000:]
    info = json.loads((tmp_path / "eval" / "eval_info.json").read_text())
    assert info["overall"]["n_episodes"] == 2 and 0 <= info["overall"]["pc_success"] <= 100
    rows = [json.loads(line) for line in log.read_text().splitlines()]
    assert len(rows) == 2 and all({"rpm", "ra", "dfsr", "dc", "seed"} <= set(row) for row in rows)
    assert len(info["overall"]["video_paths"]) == 2  # rendered offscreen
