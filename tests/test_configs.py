"""Every stage config in configs/ parses as the dataclass its command reads."""

from pathlib import Path

import draccus
import pytest

CONFIGS = Path(__file__).resolve().parents[1] / "configs"


@pytest.mark.parametrize("name", ["teacher", "proprio_ppo", "extero_ppo"])
def test_ppo_configs(name):
    from orca_lerobot.teacher.config import TrainConfig

    cfg = draccus.parse(config_class=TrainConfig, config_path=CONFIGS / f"{name}.yaml", args=[])
    assert cfg.actor == {"teacher": "teacher", "proprio_ppo": "proprio", "extero_ppo": "extero"}[name]
    assert cfg.ppo.actor_hidden_dims == [512, 512, 256, 128]


@pytest.mark.parametrize("path", sorted((CONFIGS / "pt").glob("*.yaml")), ids=lambda p: p.stem)
def test_pt_configs_parse_as_lerobot_train_configs(path):
    from lerobot.configs.train import TrainPipelineConfig

    import orca_lerobot.policies.pt  # noqa: F401  registers --policy.type=pt

    cfg = draccus.parse(config_class=TrainPipelineConfig, config_path=path, args=[])
    assert cfg.policy.type == "pt" and cfg.batch_size == 256
    stem = path.stem
    assert cfg.policy.sensor_source == ("motor" if "motor" in stem else "joint")
    if "_w" in stem:
        assert cfg.policy.n_obs_steps == int(stem.rsplit("_w", 1)[1])
    assert cfg.policy.reconstruction == ("norecon" not in stem)


def test_mcap_config_parses():
    from orca_lerobot.data.mcap_ingest import McapIngestConfig

    cfg = draccus.parse(config_class=McapIngestConfig, config_path=CONFIGS / "mcap_ingest.yaml", args=[])
    assert cfg.topics.joint_sensors and cfg.joint_name_map


def test_a_cards_resume_command_rebuilds_the_runs_config():
    """A run started with flags beside its file continues only with them (a two-group optimizer
    does not load under the file's one rate): the card's command must carry every one back."""
    import shlex

    from orca_lerobot.cli import _parse
    from orca_lerobot.teacher.config import TrainConfig, as_json
    from orca_lerobot.teacher.resume_command import NOT_CARRIED, resume_command

    config = "configs/teacher_neg_fingers.yaml"
    flags = [
        "--sim.seed=8400",
        "--sim.task.reset_xy_jitter=0.015",
        "--sim.cube_size_range_mm=[50,60]",
        "--ppo.schedule=fixed",
        "--ppo.actor_learning_rate=2e-6",
        "--sim.task.reward.scales={drop: -1000}",  # a dict field: draccus takes it whole, not by key
        "--lock_joints=[thumb_abd,thumb_mcp]",
        "--init_from=policies/teacher/neg",
        "--wall_minutes=60",
    ]
    run = as_json(_parse(TrainConfig, config, flags))
    command = resume_command(config, "runs/x", run)
    argv = shlex.split(command)
    assert argv[:4] == ["orca-lerobot", "train-teacher", "--config", config] and argv[-1] == "--resume"
    assert not any(a.startswith(("--init_from", "--wall_minutes")) for a in argv)
    rebuilt = as_json(_parse(TrainConfig, config, argv[4:-1]))
    assert rebuilt["run_dir"] == "runs/x"
    assert {k: v for k, v in rebuilt.items() if k not in NOT_CARRIED} == {
        k: v for k, v in run.items() if k not in NOT_CARRIED
    }
