"""``--teleop.type=orca_replay``: the ``action`` stream of one recorded episode, as a teleoperator."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from lerobot.teleoperators.config import TeleoperatorConfig


@TeleoperatorConfig.register_subclass("orca_replay")
@dataclass
class OrcaReplayConfig(TeleoperatorConfig):
    repo_id: str = ""
    # Local dataset folder; None: $HF_LEROBOT_HOME/<repo_id>.  Replay never downloads.
    root: Path | None = None
    episode: int = 0
    # After the last frame: hold it (False) or start the episode over (True).
    loop: bool = False

    def __post_init__(self):
        if not self.repo_id and self.root is None:
            raise ValueError("orca_replay needs --teleop.repo_id or --teleop.root")
        if self.episode < 0:
            raise ValueError(f"episode must be >= 0, got {self.episode}")
