"""The schema's per-episode sidecar (``schema.EPISODE_INFO``: how each episode was made), read."""

from __future__ import annotations

import json
from pathlib import Path

from orca_lerobot import schema


def read_episode_info(root: str | Path) -> list[dict]:
    path = Path(root) / schema.EPISODE_INFO
    if not path.exists():
        return []
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
