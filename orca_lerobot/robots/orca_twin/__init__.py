from .config_orca_twin import OrcaTwinConfig
from .orca_twin import OrcaTwin

__all__ = ["OrcaTwin", "OrcaTwinConfig"]
