from .config_orca_sweep import OrcaSweepConfig
from .orca_sweep import OrcaSweep

__all__ = ["OrcaSweep", "OrcaSweepConfig"]
