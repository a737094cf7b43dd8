"""Ingest speed of ROS 2 MCAP bags: messages/s on one core, against raw MCAP iteration in the same process.

Writes a synthetic bag (default 60 s at 200 Hz on the three JointState topics of configs/mcap_ingest.yaml,
names as ``right_<joint>``) with mcap_ros2's writer, then times, best of ``--repeats``:

* baseline: ``mcap`` reader iteration over the same file, same settings (file order, CRCs checked),
  without decoding: the floor any ingest pays;
* naive: ``iter_decoded_messages`` with mcap_ros2's DecoderFactory, every message decoded (reference);
* parse: ``read_episodes`` (read, decode, check, resample to 20 Hz);
* end_to_end: ``ingest_mcap`` including LeRobot's dataset writing (once).

Usage: python scripts/bench_mcap.py [--seconds 60] [--rate 200] [--out reports/bench_mcap.json]
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")  # one core, as the requirement is stated
os.environ.setdefault("HF_HUB_OFFLINE", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from orca_lerobot import hand  # noqa: E402
from orca_lerobot.data import mcap_ingest as M  # noqa: E402

CONFIG = Path(__file__).resolve().parents[1] / "configs" / "mcap_ingest.yaml"


def load_config() -> M.McapIngestConfig:
    import draccus

    return draccus.parse(config_class=M.McapIngestConfig, config_path=str(CONFIG), args=[])


def write_bag(path: Path, cfg: M.McapIngestConfig, seconds: float, rate: float, seed: int = 0) -> int:
    """Three JointState topics at ``rate`` Hz, slightly out of phase as real publishers are."""
    from mcap_ros2.writer import Writer

    rng = np.random.default_rng(seed)
    all_names = [f"right_{n}" for n in hand.JOINT_NAMES]
    sensed = [n for n, s in zip(all_names, hand.SENSED_MASK, strict=True) if s]
    topics = [(cfg.topics.joint_sensors, sensed), (cfg.topics.motors, all_names), (cfg.topics.commands, all_names)]
    n_msgs = int(seconds * rate)
    t0 = 1_700_000_000_000_000_000
    count = 0
    with path.open("wb") as f:
        writer = Writer(f)
        js = writer.register_msgdef(M.JOINT_STATE, M.JOINT_STATE_MSGDEF)
        for k in range(n_msgs):
            for phase, (topic, names) in enumerate(topics):
                t = t0 + int(k * 1e9 / rate) + phase * 1_000_000
                msg = {
                    "header": {"stamp": {"sec": t // 10**9, "nanosec": t % 10**9}, "frame_id": "orca_hand"},
                    "name": names,
                    "position": rng.uniform(-0.5, 0.5, len(names)).tolist(),
                    "velocity": rng.uniform(-1, 1, len(names)).tolist(),
                    "effort": [],
                }
                writer.write_message(topic, js, msg, log_time=t, publish_time=t)
                count += 1
        writer.finish()
    return count


def best_of(repeats: int, fn) -> float:
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times)


def raw_iteration(path: Path) -> int:
    from mcap.reader import make_reader

    n = 0
    with path.open("rb") as f:
        for _ in make_reader(f, validate_crcs=True).iter_messages(log_time_order=False):
            n += 1
    return n


def naive_decoding(path: Path) -> int:
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    n = 0
    with path.open("rb") as f:
        reader = make_reader(f, validate_crcs=True, decoder_factories=[DecoderFactory()])
        for item in reader.iter_decoded_messages(log_time_order=False):
            n += len(item.decoded_message.position) > 0
    return n


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--rate", type=float, default=200.0)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out", help="also write the JSON here")
    args = ap.parse_args()
    cfg = load_config()
    with tempfile.TemporaryDirectory() as tmp:
        bag = Path(tmp) / "synthetic.mcap"
        n = write_bag(bag, cfg, args.seconds, args.rate)
        assert raw_iteration(bag) == n
        baseline = best_of(args.repeats, lambda: raw_iteration(bag))
        naive = best_of(args.repeats, lambda: naive_decoding(bag))
        parse = best_of(args.repeats, lambda: M.read_episodes(bag, cfg))
        M.ingest_mcap([bag], Path(tmp) / "warmup", cfg)  # LeRobot's first dataset pays its imports
        end_to_end = best_of(1, lambda: M.ingest_mcap([bag], Path(tmp) / "dataset", cfg))
        frames = M.read_episodes(bag, cfg)[0].frames["action"].shape[0]
    rate = {k: n / v for k, v in {"baseline": baseline, "naive": naive, "parse": parse, "e2e": end_to_end}.items()}
    result = {
        "messages": n,
        "topics": 3,
        "bag_seconds": args.seconds,
        "rate_hz": args.rate,
        "frames": frames,
        "baseline_raw_iteration_msgs_per_s": round(rate["baseline"]),
        "naive_mcap_ros2_decode_msgs_per_s": round(rate["naive"]),
        "parse_resample_msgs_per_s": round(rate["parse"]),
        "end_to_end_msgs_per_s": round(rate["e2e"]),
        "parse_vs_baseline": round(rate["parse"] / rate["baseline"], 3),
        "end_to_end_vs_baseline": round(rate["e2e"] / rate["baseline"], 3),
        "requirement_msgs_per_s": 20000,
        "meets_requirement": bool(rate["e2e"] >= 20000),
        "seconds": {"baseline": baseline, "naive": naive, "parse": parse, "end_to_end": end_to_end},
    }
    text = json.dumps(result, indent=2)
    print(text)
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(text + "\n")


if __name__ == "__main__":
    main()
