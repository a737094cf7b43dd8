"""LeRobot's torchcodec traceback (no FFmpeg here) stays out of our output; real errors do not."""

import subprocess
import sys

SCRIPT = """
import logging, orca_lerobot
from lerobot.utils.import_utils import get_safe_default_video_backend
print(get_safe_default_video_backend())
logging.getLogger("lerobot.utils.import_utils").warning("a real warning")
"""


def test_the_torchcodec_fallback_is_one_debug_line_and_other_records_pass():
    r = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]
    assert r.stdout.strip() in ("pyav", "torchcodec")
    assert "libtorchcodec" not in r.stderr and "Traceback" not in r.stderr
    assert "a real warning" in r.stderr
