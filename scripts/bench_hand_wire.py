"""The ``orca_hand`` robot at 20 Hz over the emulated wire: unmodified orca-core, the emulated ORCA v1
hand in its own process (``orca_lerobot.emulator``), driven by the sweep teleop or by a ``pt``
policy as lerobot-rollout drives it (``--policy DIR``), paced as lerobot-record paces it.

Reports the control period and its jitter (|period - T|: p50 / p99 / max), missed ticks (periods
that swallowed a whole slot), the work per tick, and the bus traffic per tick as the emulator counted
it on the wire (bytes both ways, transactions by instruction) against a real bus's budget at 20 Hz:
a byte is 10 bits on the wire, so 1 Mbaud carries 5,000 bytes in a 50 ms tick (3 Mbaud 15,000).

    .venv/bin/python scripts/bench_hand_wire.py --seconds 15 [--encoders] [--policy policies/pt_joint] \
        [--out reports/bench_hand_wire.json]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).parent))
from bench_twin_loop import PolicyDriver, loop_timing  # noqa: E402


def encoder_config(tmp: Path) -> Path:
    """orca-core's bundled v1 config plus the joint-encoder joints it lacks (thumb_pip has no v1 slot)."""
    import orca_core
    from orca_core.hardware.sensing.constants import JOINT_TO_ENCODER_SLOT

    from orca_lerobot import hand as H

    dst = tmp / "config.yaml"
    shutil.copy(Path(orca_core.__file__).parent / "models" / "v1" / "orcahand-right" / "config.yaml", dst)
    sensed = [n for n, s in zip(H.JOINT_NAMES, H.SENSED_MASK, strict=True) if s and n in JOINT_TO_ENCODER_SLOT]
    with dst.open("a") as f:
        f.write(f"\njoint_encoder_joints: [{', '.join(sensed)}]\n")
    return dst


def wire_budget(stats0: dict, stats1: dict, ticks: int) -> dict:
    host = (stats1["host_bytes"] - stats0["host_bytes"]) / ticks
    device = (stats1["device_bytes"] - stats0["device_bytes"]) / ticks
    per = {k: (v - stats0["per_instruction"].get(k, 0)) / ticks for k, v in stats1["per_instruction"].items()}
    per = {k: round(v, 2) for k, v in per.items() if v}
    total = host + device
    return {
        "bytes_per_tick_host_to_motors": round(host, 1),
        "bytes_per_tick_motors_to_host": round(device, 1),
        "bytes_per_tick": round(total, 1),
        "transactions_per_tick": round((stats1["transactions"] - stats0["transactions"]) / ticks, 2),
        "transactions_per_tick_by_instruction": per,
        "budget_bytes_per_tick_1mbaud": 5000,
        "fraction_of_1mbaud_at_20hz": round(total / 5000, 4),
        "fraction_of_3mbaud_at_20hz": round(total / 15000, 4),
    }


def bench(seconds: float, fps: int, encoders: bool, policy: Path | None) -> dict:
    from lerobot.utils.feature_utils import build_dataset_frame, hw_to_dataset_features
    from lerobot.utils.robot_utils import precise_sleep

    from orca_lerobot.emulator import EmulatorProcess
    from orca_lerobot.robots.orca_hand import OrcaHand, OrcaHandConfig
    from orca_lerobot.teleoperators.orca_sweep import OrcaSweep, OrcaSweepConfig

    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        emu = EmulatorProcess(encoders=encoders).start()
        try:
            robot = OrcaHand(
                OrcaHandConfig(
                    id="bench",
                    port=emu.motor_port,
                    encoder_port=emu.encoder_port or "auto",
                    calibration_dir=tmp,
                    calibration_path=emu.truth_calibration(tmp / "calibration.yaml"),
                    use_joint_encoders=encoders,
                    config_path=encoder_config(tmp) if encoders else None,
                    control_hz=fps,
                )
            )
            teleop = OrcaSweep(OrcaSweepConfig(group="all", fps=fps, calibration_dir=tmp))
            ds_features = {
                **hw_to_dataset_features(robot.action_features, "action"),
                **hw_to_dataset_features(robot.observation_features, "observation"),
            }
            driver = PolicyDriver(policy, ds_features) if policy else None
            teleop.connect()
            robot.connect()
            warmup_ms = None
            if driver is not None:  # the first call builds the policy's kernels (~0.5-2 s here): not a tick
                t0 = time.perf_counter()
                driver(build_dataset_frame(ds_features, robot.get_observation(), prefix="observation"))
                driver.policy.reset()
                warmup_ms = (time.perf_counter() - t0) * 1e3
            period = 1.0 / fps
            n = int(round(seconds * fps))
            starts, work = np.empty(n), np.empty(n)
            stats0 = emu.stats()
            try:
                for i in range(n):
                    t0 = time.perf_counter()
                    starts[i] = t0
                    obs = robot.get_observation()
                    frame = build_dataset_frame(ds_features, obs, prefix="observation")
                    robot.send_action(driver(frame) if driver else teleop.get_action())
                    work[i] = time.perf_counter() - t0
                    precise_sleep(max(period - work[i], 0.0))
                stats1 = emu.stats()
            finally:
                robot.disconnect()
                teleop.disconnect()
        finally:
            emu.stop()
    periods = np.diff(starts)
    missed = int(np.sum(np.maximum(np.round(periods / period) - 1, 0)))
    return {
        "robot": "orca_hand over the emulated bus (orca-core 0.12, emulator in its own process)",
        "driver": f"pt policy {policy}" if policy else "orca_sweep teleop",
        "joint_encoders": encoders,
        "motor_baud": 3_000_000,
        "fps": fps,
        **loop_timing(starts, work, period),
        "missed_ticks": missed,
        "worst_period_tick": int(np.argmax(np.abs(periods - period))) + 1,
        "overruns": int(np.sum(work > period)),
        "policy_first_call_ms_untimed": warmup_ms,
        "bus": wire_budget(stats0, stats1, n),
        "emulator_reply_latency_ms": stats1["reply_latency_ms"],
        "encoder_frames_per_s": round((stats1["encoder_frames"] - stats0["encoder_frames"]) / (n * period), 1),
        "load_average_1min": round(os.getloadavg()[0], 2),
        "cpus": os.cpu_count(),
    }


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seconds", type=float, default=60.0)
    p.add_argument("--fps", type=int, default=20)
    p.add_argument("--encoders", action="store_true", help="use_joint_encoders: orca-core's 200 Hz joint loop too")
    p.add_argument("--policy", type=Path, default=None, help="a pt policy folder instead of the sweep teleop")
    p.add_argument("--out", type=Path, default=None, help="a JSON file of runs: this one is stored under --name")
    p.add_argument("--name", default=None, help="the run's key in --out (default: driver and encoders)")
    args = p.parse_args()
    result = bench(args.seconds, args.fps, args.encoders, args.policy)
    result["command"] = " ".join(["scripts/bench_hand_wire.py", *sys.argv[1:]])
    print(json.dumps(result, indent=2))
    if args.out is not None:
        name = args.name or f"{args.policy.name if args.policy else 'sweep'}{'_encoders' if args.encoders else ''}"
        runs = json.loads(args.out.read_text()) if args.out.is_file() else {}
        runs[name] = result
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(runs, indent=2) + "\n")


if __name__ == "__main__":
    main()
