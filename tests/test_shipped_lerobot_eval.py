"""Every shipped pt policy runs under lerobot-eval's autocast (their configs have use_amp: true)."""

import json
from pathlib import Path

import pytest
import torch

ROOT = Path(__file__).resolve().parents[1]
SHIPPED_PT = sorted(
    p
    for p in (ROOT / "policies").iterdir()
    if (p / "config.json").is_file() and json.loads((p / "config.json").read_text()).get("type") == "pt"
)


def test_there_are_shipped_pt_policies_with_use_amp():
    assert SHIPPED_PT and any(json.loads((p / "config.json").read_text()).get("use_amp") for p in SHIPPED_PT)


@pytest.mark.parametrize("path", SHIPPED_PT, ids=lambda p: p.name)
def test_select_action_under_autocast_returns_float32(path):
    """lerobot-eval wraps the rollout in torch.autocast when use_amp is set, then calls .numpy()
    on the action, which refuses bfloat16."""
    from orca_lerobot.policies.pt.modeling_pt import PTPolicy

    policy = PTPolicy.from_pretrained(str(path)).eval()
    policy.reset()
    batch = {k: torch.zeros(2, *ft.shape) for k, ft in policy.config.input_features.items()}
    with torch.no_grad(), torch.autocast(device_type="cpu"):
        action = policy.select_action(batch)
        chunk = policy.predict_action_chunk(
            {k: v[:, None].repeat(1, policy.config.n_obs_steps, 1) for k, v in batch.items()}
        )
    assert action.dtype == torch.float32 and chunk.dtype == torch.float32
    assert torch.isfinite(action).all()


def test_readme_lerobot_eval_command_on_the_shipped_pt_joint(lerobot_cli, tmp_path):
    """The README's command, with a short episode: exit 0 and the paper's metrics logged."""
    log = tmp_path / "orca_metrics.jsonl"
    r = lerobot_cli(
        "lerobot-eval",
        f"--policy.path={ROOT / 'policies' / 'pt_joint'}",
        "--env.type=orca_cube",
        "--env.episode_seconds=0.5",
        f"--env.metrics_log={log}",
        "--eval.n_episodes=2",
        "--eval.batch_size=2",
        f"--output_dir={tmp_path / 'eval'}",
        "--policy.device=cpu",
    )
    assert r.returncode == 0, r.stderr[-3000:]
    rows = [json.loads(line) for line in log.read_text().splitlines()]
    assert len(rows) == 2 and all({"rpm", "ra", "dfsr", "dc"} <= set(row) for row in rows)
