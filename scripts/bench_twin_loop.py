"""Control-loop timing of the twin driven by the sweep teleop, or by a ``pt`` policy as
lerobot-rollout drives it (``--policy DIR``: LeRobot's preprocessor -> ``select_action`` ->
postprocessor each tick), paced as lerobot-record paces it.

Each tick does what ``lerobot_record.record_loop`` does (observation, teleop action, send_action, the
dataset frame built from both), then ``precise_sleep`` for the rest of the period.  Prints JSON:
the control period (mean), its jitter against the nominal period (p50 / p99 / max of |period - T|),
and the work per tick, in ms.

    .venv/bin/python scripts/bench_twin_loop.py --seconds 20 [--out reports/bench_twin_loop.json]
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402


class PolicyDriver:
    """A LeRobot ``pt`` policy as the action source, the way ``lerobot-rollout``'s sync engine runs it."""

    def __init__(self, path: Path, ds_features: dict):
        import torch
        from lerobot.policies.factory import make_pre_post_processors

        from orca_lerobot.policies.pt.modeling_pt import PTPolicy
        from orca_lerobot.robots.features import vector_to_action

        torch.set_num_threads(1)
        self.policy = PTPolicy.from_pretrained(str(path)).eval()
        self.policy.config.device = "cpu"
        self.pre, self.post = make_pre_post_processors(self.policy.config, pretrained_path=str(path))
        self.features, self.to_action, self.torch = ds_features, vector_to_action, torch

    def __call__(self, frame: dict) -> dict:
        from lerobot.policies.utils import prepare_observation_for_inference

        with self.torch.inference_mode():
            obs = prepare_observation_for_inference(dict(frame), self.torch.device("cpu"), "", "orca_twin")
            action = self.post(self.policy.select_action(self.pre(obs)))
        return self.to_action(action.squeeze(0).numpy())


def bench(seconds: float, fps: int, seed: int, policy: Path | None = None) -> dict:
    from lerobot.utils.feature_utils import build_dataset_frame, hw_to_dataset_features
    from lerobot.utils.robot_utils import precise_sleep

    from orca_lerobot.robots.orca_twin import OrcaTwin, OrcaTwinConfig
    from orca_lerobot.teleoperators.orca_sweep import OrcaSweep, OrcaSweepConfig

    with tempfile.TemporaryDirectory() as tmp:  # the devices' calibration dirs: nothing goes there
        robot = OrcaTwin(OrcaTwinConfig(id="bench", calibration_dir=Path(tmp), seed=seed, control_hz=fps))
        teleop = OrcaSweep(OrcaSweepConfig(group="all", fps=fps, calibration_dir=Path(tmp)))
    ds_features = {
        **hw_to_dataset_features(robot.action_features, "action"),
        **hw_to_dataset_features(robot.observation_features, "observation"),
    }
    driver = PolicyDriver(policy, ds_features) if policy else None
    teleop.connect()
    robot.connect()
    period = 1.0 / fps
    n = int(round(seconds * fps))
    starts = np.empty(n)
    work = np.empty(n)
    try:
        for i in range(n):
            t0 = time.perf_counter()
            starts[i] = t0
            obs = robot.get_observation()
            frame = build_dataset_frame(ds_features, obs, prefix="observation")
            act = driver(frame) if driver else teleop.get_action()
            robot.send_action(act)
            frame.update(build_dataset_frame(ds_features, act, prefix="action"))
            dt = time.perf_counter() - t0
            work[i] = dt
            precise_sleep(max(period - dt, 0.0))
    finally:
        robot.disconnect()
        teleop.disconnect()
    return {
        "robot": "orca_twin",
        "driver": f"pt policy {policy}" if policy else "orca_sweep teleop",
        "fps": fps,
        **loop_timing(starts, work, period),
        "cube_drops": int(robot.drops),
    }


def loop_timing(starts: np.ndarray, work: np.ndarray, period: float) -> dict:
    """A paced loop's ticks, period, jitter (|period - T|) and work per tick, in ms."""
    periods = np.diff(starts)
    jitter = np.abs(periods - period) * 1e3
    return {
        "ticks": len(starts),
        "seconds": float(starts[-1] - starts[0] + period),
        "period_ms_nominal": period * 1e3,
        "period_ms_mean": float(periods.mean() * 1e3),
        "jitter_ms_p50": float(np.percentile(jitter, 50)),
        "jitter_ms_p99": float(np.percentile(jitter, 99)),
        "jitter_ms_max": float(jitter.max()),
        "work_ms_mean": float(work.mean() * 1e3),
        "work_ms_p99": float(np.percentile(work * 1e3, 99)),
    }


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seconds", type=float, default=20.0)
    p.add_argument("--fps", type=int, default=20)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--policy", type=Path, default=None, help="a pt policy folder instead of the sweep teleop")
    p.add_argument("--out", type=Path, default=None)
    args = p.parse_args()
    result = bench(args.seconds, args.fps, args.seed, args.policy)
    text = json.dumps(result, indent=2)
    print(text)
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(text + "\n")


if __name__ == "__main__":
    main()
