from .config_orca_hand import OrcaHandConfig
from .orca_hand import OrcaCalibrationError, OrcaEncoderError, OrcaHand, OrcaHandConnectionError, OrcaHandError

__all__ = [
    "OrcaCalibrationError",
    "OrcaEncoderError",
    "OrcaHand",
    "OrcaHandConfig",
    "OrcaHandConnectionError",
    "OrcaHandError",
]
