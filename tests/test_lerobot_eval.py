"""lerobot-eval runs a pt policy on --env.type=orca_cube unchanged, and the paper's metrics are logged."""

import json


def test_lerobot_eval_on_orca_cube_with_a_pt_policy(tiny_pt, lerobot_cli, tmp_path):
    log = tmp_path / "orca_metrics.jsonl"
    r = lerobot_cli(
        "lerobot-eval",
        f"--policy.path={tiny_pt}",
        "--env.type=orca_cube",
        "--env.episode_seconds=1.5",
        f"--env.metrics_log={log}",
        "--eval.n_episodes=2",
        "--eval.batch_size=2",
        f"--output_dir={tmp_path / 'eval'}",
        "--policy.device=cpu",
    )
    assert r.returncode == 0, r.stderr[-3000:]
    info = json.loads((tmp_path / "eval" / "eval_info.json").read_text())
    assert info["overall"]["n_episodes"] == 2 and 0 <= info["overall"]["pc_success"] <= 100
    rows = [json.loads(line) for line in log.read_text().splitlines()]
    assert len(rows) == 2 and all({"rpm", "ra", "dfsr", "dc", "seed"} <= set(row) for row in rows)
    assert len(info["overall"]["video_paths"]) == 2  # rendered offscreen
