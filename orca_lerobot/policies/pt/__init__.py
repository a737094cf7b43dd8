"""The Proprioceptive Transformer, registered with LeRobot as ``pt``."""

from orca_lerobot.policies.pt.configuration_pt import PTConfig

__all__ = ["PTConfig"]
