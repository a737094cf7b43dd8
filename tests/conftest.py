import os

# Tests share two cores with whatever else runs; keep each test single-threaded.
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("HF_HUB_OFFLINE", "1")

import dataclasses  # noqa: E402

import pytest  # noqa: E402


@pytest.fixture(scope="session")
def random_teacher(tmp_path_factory):
    """A PPO actor folder with the teacher's architecture, freshly initialized (seeded)."""
    import torch

    from orca_lerobot.teacher.config import PPOConfig
    from orca_lerobot.teacher.policy import actor_model_cfg, build_actor, export_policy

    torch.manual_seed(0)
    p = PPOConfig()
    cfg = actor_model_cfg(p.actor_hidden_dims, p.activation, p.init_std)
    model = build_actor({"teacher": 81}, "teacher", cfg)
    return export_policy(model, "teacher", {"teacher": 81}, cfg, tmp_path_factory.mktemp("teacher"), {"note": "random"})


@pytest.fixture(scope="session")
def tiny_dataset(tmp_path_factory, random_teacher):
    """24 short simulated episodes (4 s) of the shared schema, privileged keys included."""
    from orca_lerobot.data.collect import CollectConfig, collect
    from orca_lerobot.sim.batch import SimConfig
    from orca_lerobot.sim.task import TaskConfig

    root = tmp_path_factory.mktemp("data") / "tiny"
    sim = SimConfig(num_envs=12, nthread=1, seed=11, task=dataclasses.replace(TaskConfig(), episode_seconds=4.0))
    result = collect(
        CollectConfig(
            actor=str(random_teacher),
            episodes=24,
            root=str(root),
            repo_id="local/tiny",
            sim=sim,
            progress=False,
            min_episode_steps=5,
        )
    )
    return result
