"""orca-lerobot: ORCA hand cube rotation from joint sensors, with LeRobot."""

import os

# Offscreen rendering (lerobot-eval's videos) needs a GL backend before mujoco is imported;
# EGL works headless, here and on a GPU. A user's own MUJOCO_GL wins.
os.environ.setdefault("MUJOCO_GL", "egl")
