"""orca-lerobot: ORCA hand cube rotation from joint sensors, with LeRobot."""

import logging
import os

# Offscreen rendering (lerobot-eval's videos) needs a GL backend before mujoco is imported;
# EGL works headless, here and on a GPU. A user's own MUJOCO_GL wins.
os.environ.setdefault("MUJOCO_GL", "egl")

TORCHCODEC_FALLBACK = "'torchcodec' is installed but cannot be loaded"


class _TorchcodecFallback(logging.Filter):
    """LeRobot logs torchcodec's whole loading traceback (FFmpeg missing) on every command, then
    falls back to PyAV. This project's datasets are state-only and never decode video, so that
    record is cut to one debug line; every other record, a real error included, passes as is."""

    def filter(self, record: logging.LogRecord) -> bool:
        if TORCHCODEC_FALLBACK not in record.getMessage():
            return True
        logging.getLogger(__name__).debug("torchcodec cannot load (no FFmpeg): LeRobot falls back to PyAV")
        return False


logging.getLogger("lerobot.utils.import_utils").addFilter(_TorchcodecFallback())
