"""The Proprioceptive Transformer, registered with LeRobot as ``pt`` (its processor step too, so
that a saved pipeline loads wherever the plugin is imported)."""

from orca_lerobot.policies.pt.configuration_pt import PTConfig
from orca_lerobot.policies.pt.processor_pt import OrcaStateSplitterStep

__all__ = ["OrcaStateSplitterStep", "PTConfig"]
