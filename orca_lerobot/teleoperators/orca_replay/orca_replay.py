"""Replay the ``action`` column of one dataset episode, one frame per ``get_action``.

Accepts both namings of the 17 joint targets: ``<joint>.pos`` (what lerobot-record writes from the
ORCA robots) and bare ``<joint>`` (the project's schema writer), in any column order.  The dataset
must be on disk: a replay onto hardware should never depend on a download.
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
from lerobot.teleoperators.teleoperator import Teleoperator
from lerobot.utils.decorators import check_if_already_connected, check_if_not_connected

from orca_lerobot import hand as H
from orca_lerobot import schema
from orca_lerobot.robots import features

from .config_orca_replay import OrcaReplayConfig

logger = logging.getLogger(__name__)


def dataset_root(repo_id: str, root: str | Path | None) -> Path:
    if root is not None:
        return Path(root)
    from lerobot.utils.constants import HF_LEROBOT_HOME

    return HF_LEROBOT_HOME / repo_id


def load_episode_actions(repo_id: str, root: str | Path | None, episode: int) -> tuple[np.ndarray, int]:
    """(T, 17) joint targets of ``episode`` in the joint-table order, and the dataset's fps."""
    from lerobot.datasets.dataset_metadata import LeRobotDatasetMetadata
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    path = dataset_root(repo_id, root)
    if not (path / "meta" / "info.json").is_file():
        raise FileNotFoundError(f"no LeRobot dataset at {path} (repo_id={repo_id!r}): nothing to replay")
    meta = LeRobotDatasetMetadata(repo_id, root=path)
    if not 0 <= episode < meta.total_episodes:
        raise ValueError(f"episode {episode} is not in {path}: it has episodes 0-{meta.total_episodes - 1}")
    spec = meta.features.get(features.ACTION_KEY)
    if spec is None:
        raise ValueError(f"{path} has no '{features.ACTION_KEY}' feature to replay")
    names = [n.removesuffix(features.ACTION_SUFFIX) for n in spec["names"]]
    if sorted(names) != sorted(H.JOINT_NAMES):
        raise ValueError(f"{path}: action names {spec['names']} are not the ORCA hand's 17 joints")
    order = [names.index(n) for n in H.JOINT_NAMES]
    dataset = LeRobotDataset(repo_id, root=path, episodes=[episode], download_videos=False)
    column = dataset.select_columns(features.ACTION_KEY)
    actions = np.stack([np.asarray(column[i][features.ACTION_KEY], dtype=float) for i in range(dataset.num_frames)])
    if len(actions) == 0:
        raise ValueError(f"episode {episode} of {path} has no frames")
    return actions[:, order], int(meta.fps)


class OrcaReplay(features.ScriptedTeleopMixin, Teleoperator):
    config_class = OrcaReplayConfig
    name = "orca_replay"

    def __init__(self, config: OrcaReplayConfig):
        super().__init__(config)
        self.config = config
        self.actions: np.ndarray | None = None
        self.fps: int | None = None
        self.index = 0

    @property
    def is_connected(self) -> bool:
        return self.actions is not None

    @property
    def finished(self) -> bool:
        return self.actions is not None and not self.config.loop and self.index >= len(self.actions)

    @check_if_already_connected
    def connect(self, calibrate: bool = True) -> None:
        c = self.config
        self.actions, self.fps = load_episode_actions(c.repo_id, c.root, c.episode)
        if self.fps != schema.FPS:
            logger.warning("replaying a %d fps episode; the ORCA robots run at %d fps", self.fps, schema.FPS)
        self.index = 0

    @check_if_not_connected
    def get_action(self) -> dict[str, float]:
        n = len(self.actions)
        if self.index >= n and not self.config.loop and self.index == n:
            logger.info("episode %d replayed (%d frames): holding its last action", self.config.episode, n)
        i = self.index % n if self.config.loop else min(self.index, n - 1)
        self.index += 1
        return features.vector_to_action(self.actions[i])

    @check_if_not_connected
    def disconnect(self) -> None:
        self.actions = None
