"""A collection over the general task records each episode's own cube size."""

import dataclasses

from orca_lerobot.data.episode_info import read_episode_info
from orca_lerobot.rollout.collect import CollectConfig, collect
from orca_lerobot.sim.batch import SimConfig
from orca_lerobot.sim.task import TaskConfig


def test_episodes_carry_their_drawn_cube_size(random_teacher, tmp_path):
    task = dataclasses.replace(TaskConfig(), episode_seconds=1.0)
    sim = SimConfig(num_envs=4, nthread=1, seed=77, task=task, cube_size_range_mm=(45.0, 65.0))
    root = tmp_path / "sizes"
    collect(
        CollectConfig(
            actor=str(random_teacher),
            episodes=4,
            root=str(root),
            repo_id="local/sizes",
            sim=sim,
            progress=False,
            min_episode_steps=5,
        )
    )
    sizes = [e["cube_size_mm"] for e in read_episode_info(root)]
    assert len(sizes) == 4 and all(45 <= s <= 65 for s in sizes) and len(set(sizes)) > 1
