"""PT speed on this machine, one run, one JSON (``make bench-pt``).

* inference: one 20 Hz control step at batch 1 on one thread (LeRobot preprocessor ->
  ``select_action`` -> postprocessor), p50 / p99 over 1,000 steps, eager PyTorch (the baseline)
  against the policy's default optimized inference (a frozen TorchScript trace), beside the same
  network exported to ONNX and run by onnxruntime (one thread);
* training: samples/s of PT's training step (forward, backward, AdamW) at batch 256, T = 10, in
  fp32 and in bf16 autocast (AMX where the CPU has it);
* data: samples/s that ``FastWindowDataset`` (+ the preprocessor) serves, against LeRobot's own
  ``LeRobotDataset`` reader on the same windows, and the ratio of loader to training speed.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

import numpy as np
import torch


def percentiles(ts: list[float]) -> dict[str, float]:
    a = np.asarray(ts) * 1000
    return {"p50_ms": round(float(np.percentile(a, 50)), 3), "p99_ms": round(float(np.percentile(a, 99)), 3)}


def tiny_dataset(root: Path) -> Path:
    from orca_lerobot.rollout.collect import collect_short
    from orca_lerobot.teacher.policy import export_random_actor

    actor = export_random_actor(root / "actor", note="random init, for benchmarking")
    return Path(collect_short(actor, root / "ds", "local/bench", episodes=16, episode_seconds=8.0, num_envs=16)["root"])


class OnnxPT(torch.nn.Module):
    """PT's network on normalized windows, for export."""

    def __init__(self, policy):
        super().__init__()
        self.policy = policy
        self.keys = list(policy.config.input_features)

    def forward(self, *windows: torch.Tensor) -> torch.Tensor:
        return self.policy._encode(dict(zip(self.keys, windows, strict=True)))["action"]


def bench_inference(policy, pre, post, steps: int) -> dict:
    """The control step and the network alone, eager (the baseline) and optimized (the default)."""
    from orca_lerobot.policies.pt.configuration_pt import student_inputs

    feats = student_inputs(policy.config.sensor_source)
    frames = [{k: torch.randn(1, f.shape[0]) for k, f in feats.items()} for _ in range(steps + 50)]
    windows = {k: torch.randn(1, policy.config.n_obs_steps, f.shape[0]) for k, f in feats.items()}
    out = {}
    for mode, optimized in (("eager", False), ("optimized", True)):
        policy.config.optimized_inference = optimized
        policy.reset()
        ts = []
        with torch.inference_mode():
            for i, f in enumerate(frames):
                t = time.perf_counter()
                post(policy.select_action(pre(f)))
                if i >= 50:
                    ts.append(time.perf_counter() - t)
        out[f"torch_{mode}_control_step"] = percentiles(ts)
        ts = []
        with torch.inference_mode():
            for i in range(steps + 50):
                t = time.perf_counter()
                policy.predict_action_chunk(windows)
                if i >= 50:
                    ts.append(time.perf_counter() - t)
        out[f"torch_{mode}_network_only"] = percentiles(ts)
    policy.config.optimized_inference = True
    out["onnxruntime_network_only"] = bench_onnx(policy, list(windows.values()), steps)
    base, fast = out["torch_eager_control_step"], out["torch_optimized_control_step"]
    out["optimized_over_eager_p50"] = round(base["p50_ms"] / fast["p50_ms"], 2)
    out["optimized_over_eager_p99"] = round(base["p99_ms"] / fast["p99_ms"], 2)
    return out


def bench_onnx(policy, windows: list[torch.Tensor], steps: int) -> dict:
    import onnxruntime as ort

    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "pt.onnx")
        module = OnnxPT(policy).eval()
        names = [f"in{i}" for i in range(len(windows))]
        torch.onnx.export(
            module, tuple(windows), path, input_names=names, output_names=["action"], dynamo=False, opset_version=17
        )
        so = ort.SessionOptions()
        so.intra_op_num_threads = 1
        so.inter_op_num_threads = 1
        sess = ort.InferenceSession(path, so, providers=["CPUExecutionProvider"])
        feed = {n: w.numpy() for n, w in zip(names, windows, strict=True)}
        with torch.inference_mode():
            ref = module(*windows).numpy()
        got = sess.run(None, feed)[0]
        ts = []
        for i in range(steps + 50):
            t = time.perf_counter()
            sess.run(None, feed)
            if i >= 50:
                ts.append(time.perf_counter() - t)
    return {**percentiles(ts), "max_abs_diff_vs_torch": float(np.abs(ref - got).max())}


def bench_training(policy, batch: dict, steps: int) -> dict:
    opt = torch.optim.AdamW(policy.parameters(), lr=1e-5, weight_decay=0.01)
    policy.train()
    out = {}
    for mode in ("fp32", "bf16_autocast"):
        for i in range(steps + 2):
            if i == 2:
                t = time.perf_counter()
            with torch.autocast("cpu", dtype=torch.bfloat16, enabled=mode != "fp32"):
                loss, _ = policy.forward(batch)
            loss.backward()
            opt.step()
            opt.zero_grad()
        dt = (time.perf_counter() - t) / steps
        out[mode] = {"step_s": round(dt, 4), "samples_per_s": round(len(batch["action"]) / dt)}
    policy.eval()
    out["bf16_over_fp32"] = round(out["bf16_autocast"]["samples_per_s"] / out["fp32"]["samples_per_s"], 2)
    return out


def bench_data(root: Path, policy_cfg, pre, batch_size: int) -> dict:
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    from orca_lerobot.data.fast_dataset import FastWindowDataset
    from orca_lerobot.student.train import resolve_delta_indices

    fast = FastWindowDataset(
        "local/bench", root, resolve_delta_indices(policy_cfg, LeRobotDataset("local/bench", root=root).meta.features)
    )
    rng = np.random.default_rng(0)
    t, n = time.perf_counter(), 0
    while time.perf_counter() - t < 2.0:
        pre(fast.batch(rng.integers(0, len(fast), batch_size)))
        n += batch_size
    fast_rate = n / (time.perf_counter() - t)
    dt = 1.0 / 20
    slow = LeRobotDataset(
        "local/bench",
        root=root,
        delta_timestamps={k: [i * dt for i in policy_cfg.observation_delta_indices] for k in fast.delta_indices},
    )
    t, n = time.perf_counter(), 0
    while time.perf_counter() - t < 2.0:
        slow[int(rng.integers(0, len(slow)))]
        n += 1
    return {
        "fast_window_dataset_samples_per_s": round(fast_rate),
        "lerobot_dataset_samples_per_s": round(n / (time.perf_counter() - t), 1),
        "batch": fast.batch(np.arange(batch_size)),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=1000, help="inference steps")
    ap.add_argument("--train-steps", type=int, default=8)
    ap.add_argument("--batch", type=int, default=256)
    ap.add_argument("--threads", type=int, default=0, help="training threads (0: all cores)")
    ap.add_argument("--out", default="reports/bench_pt.json")
    args = ap.parse_args()
    from lerobot.datasets.lerobot_dataset import LeRobotDatasetMetadata
    from lerobot.policies import make_policy, make_pre_post_processors

    from orca_lerobot.policies.pt.configuration_pt import PTConfig

    with tempfile.TemporaryDirectory() as d:
        root = tiny_dataset(Path(d))
        meta = LeRobotDatasetMetadata("local/bench", root=root)
        cfg = PTConfig(device="cpu")
        policy = make_policy(cfg, ds_meta=meta).eval()
        pre, post = make_pre_post_processors(cfg, dataset_stats=meta.stats)
        torch.set_num_threads(1)
        result: dict = {"inference_batch1_one_thread": bench_inference(policy, pre, post, args.steps)}
        threads = args.threads or len(os.sched_getaffinity(0))
        torch.set_num_threads(threads)
        data = bench_data(root, cfg, pre, args.batch)
        batch = pre(data.pop("batch"))
        train = bench_training(policy, batch, args.train_steps)
        result["training_batch256_T10"] = {"threads": threads, **train}
        result["data"] = data
        best = max(train[mode]["samples_per_s"] for mode in ("fp32", "bf16_autocast"))
        result["data"]["loader_over_training"] = round(data["fast_window_dataset_samples_per_s"] / best, 1)
        result["targets"] = {
            "inference_p99_ms": "<= 2",
            "training_samples_per_s": ">= 1500",
            "loader_over_training": ">= 3",
        }
    text = json.dumps(result, indent=2)
    print(text)
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(text + "\n")


if __name__ == "__main__":
    main()
