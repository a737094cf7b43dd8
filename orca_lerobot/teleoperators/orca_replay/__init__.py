from .config_orca_replay import OrcaReplayConfig
from .orca_replay import OrcaReplay

__all__ = ["OrcaReplay", "OrcaReplayConfig"]
