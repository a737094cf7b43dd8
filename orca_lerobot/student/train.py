"""``orca-lerobot train-pt``: ``lerobot-train`` for state-only datasets, at CPU speed.

It takes ``lerobot-train``'s own config and flags (``TrainPipelineConfig``: ``--policy.type=pt``,
``--dataset.repo_id``, ``--dataset.root``, ``--batch_size``, ``--steps``, ``--output_dir``,
``--policy.path`` to fine-tune ...) and runs LeRobot's own pieces: ``make_policy``,
``make_pre_post_processors``, ``make_optimizer_and_scheduler``, ``update_policy`` (the training
step of ``lerobot-train``), ``save_checkpoint``.  Only the data path differs: LeRobot's reader
serves about 30 windows/s here, ``FastWindowDataset`` the same items at >100k/s.  The output
folder is ``lerobot-train``'s (``checkpoints/<step>/pretrained_model``), plus TensorBoard logs
and ``loss_curve.csv``.

Before the first step the dataset is validated (``validate-dataset``'s checks but LeRobot's load,
which the fast loader replaces), so that NaN, missing statistics, a wrong fps or shape, or a
mistyped ``--dataset.root`` stop it with one line naming the folder, not a Hub connection error or
a reshape error; nothing is written before.  A non-finite loss stops training at that step,
naming the loss term, before a checkpoint of it is saved.

Under ``accelerate launch --num_processes N`` it trains data-parallel as ``lerobot-train`` does:
``--batch_size`` is per process (the global batch is ``batch_size x N``); every process draws the
same permutation and takes its own slice of each global batch, DDP averages the gradients, and the
logged loss is the mean over processes, so the curve is the one process's at the same global
batch.  Only the main process writes the output folder.
"""

import csv
import json
import logging
import time
from pathlib import Path

import numpy as np
import torch
from lerobot.utils.constants import (
    CHECKPOINTS_DIR,
    LAST_CHECKPOINT_LINK,
    PRETRAINED_MODEL_DIR,
    TRAINING_STATE_DIR,
    TRAINING_STEP,
)
from tqdm import tqdm

from orca_lerobot.bf16 import use_bf16


def last_checkpoint(run_dir: str | Path) -> Path:
    """``checkpoints/last`` of a train-pt (lerobot-train) output folder, by LeRobot's own names."""
    return Path(run_dir) / CHECKPOINTS_DIR / LAST_CHECKPOINT_LINK


def last_pretrained(run_dir: str | Path) -> Path:
    """The policy folder of a train-pt run's last checkpoint (what ``--policy.path`` loads)."""
    return last_checkpoint(run_dir) / PRETRAINED_MODEL_DIR


def last_step(run_dir: str | Path) -> int | None:
    """The step of a train-pt run's last checkpoint; None before its first one."""
    f = last_checkpoint(run_dir) / TRAINING_STATE_DIR / TRAINING_STEP
    return json.loads(f.read_text())["step"] if f.is_file() else None


def is_finished(run_dir: str | Path) -> bool:
    """Whether the run's last checkpoint is its final step: train-pt saves every ``save_freq`` steps,
    so a run killed mid-training also has a loadable ``checkpoints/last``."""
    cfg = last_pretrained(run_dir) / "train_config.json"
    step = last_step(run_dir)
    if step is None or not cfg.is_file():
        return False
    return step == json.loads(cfg.read_text()).get("steps")


def autocast_dtype(policy_cfg) -> torch.dtype | None:
    """lerobot-train's rule: a policy's ``use_amp`` turns on the device's autocast dtype (bf16 on a
    CPU, where AMX runs PT's training step 2.2-2.5x faster than fp32 here; fp32 on a CPU without
    native bf16, ``orca_lerobot.bf16``). Applied with
    ``torch.autocast`` around LeRobot's ``update_policy`` rather than through the Accelerator,
    whose process-wide state cannot change precision between two in-process runs (demo, report)."""
    device = torch.device(policy_cfg.device or "cpu")
    if not use_bf16(getattr(policy_cfg, "use_amp", False), device, "train-pt"):
        return None
    return torch.get_autocast_dtype(device.type)


def resolve_delta_indices(policy_cfg, features: dict) -> dict[str, list[int]]:
    """As LeRobot's ``resolve_delta_timestamps``: the observation window for every observation key."""
    idx = policy_cfg.observation_delta_indices
    out = {k: list(idx) for k in features if k.startswith("observation.")} if idx else {}
    if policy_cfg.action_delta_indices:
        out["action"] = list(policy_cfg.action_delta_indices)
    return out


class TrainDataError(ValueError):
    """The dataset train-pt was given cannot train a policy; the message names the folder."""


class NonFiniteLossError(FloatingPointError):
    """Training diverged: the loss (or one of its terms) is NaN or inf."""


def check_dataset(repo_id: str, root: str | Path | None) -> None:
    """The dataset folder exists and passes ``validate-dataset`` (without LeRobot's slow load)."""
    from orca_lerobot.data.validate import validate_dataset

    if root is None:
        return  # a Hub dataset: LeRobot's own download and checks
    root = Path(root)
    if not root.is_dir():
        raise TrainDataError(f"--dataset.root {root}: folder not found")
    problems = validate_dataset(root, repo_id=repo_id, load=False)
    if problems:
        more = f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""
        raise TrainDataError(
            f"--dataset.root {root}: not a valid dataset: {problems[0]}{more}; `orca-lerobot validate-dataset "
            f"{root}` lists every problem"
        )


def check_loss(step: int, loss: float, logs: dict | None) -> None:
    """Stop at the first non-finite loss, naming the step and the term that went first."""
    terms = {k: float(v) for k, v in (logs or {}).items() if k.startswith("loss")}
    bad = [k for k, v in terms.items() if not np.isfinite(v)]
    if bad or not np.isfinite(loss):
        raise NonFiniteLossError(
            f"step {step}: non-finite loss {loss} (terms: {', '.join(bad) or 'loss'}; "
            f"{', '.join(f'{k}={v:.4g}' for k, v in terms.items())}); stopped before saving this step"
        )


def make_accelerator(policy_cfg):
    """LeRobot's Accelerator for ``lerobot-train``, precision aside: CPU when the policy says so, the
    scheduler stepped once per optimizer step whatever the world size, and DDP tolerating heads a
    variant leaves out of the loss (no reconstruction).  Precision is ``torch.autocast`` around the
    step (``autocast_dtype``), not the Accelerator's process-wide setting."""
    from accelerate import Accelerator
    from accelerate.utils import DistributedDataParallelKwargs

    return Accelerator(
        cpu=(policy_cfg.device or "cpu") == "cpu",
        step_scheduler_with_optimizer=False,
        kwargs_handlers=[DistributedDataParallelKwargs(find_unused_parameters=True)],
    )


def shard_rows(order: np.ndarray, cursor: int, batch_size: int, rank: int, world: int) -> np.ndarray:
    """This process's ``batch_size`` rows of the global batch ``order[cursor : cursor + batch_size * world]``:
    the processes together see exactly the one-process batch at the same global size."""
    start = cursor + rank * batch_size
    return order[start : start + batch_size]


def mean_over_processes(accelerator, loss: float, logs: dict | None) -> tuple[float, dict]:
    """The loss and its terms averaged over processes (each holds one slice of the global batch), in one
    all-reduce; with equal slices and mean losses this is the loss of the whole global batch."""
    logs = dict(logs or {})
    if accelerator.num_processes == 1:
        return loss, logs
    keys = [k for k, v in logs.items() if isinstance(v, int | float)]
    t = torch.tensor([loss, *(float(logs[k]) for k in keys)], dtype=torch.float64, device=accelerator.device)
    t = accelerator.reduce(t, reduction="mean").cpu()
    logs.update({k: float(v) for k, v in zip(keys, t[1:].tolist(), strict=True)})
    return float(t[0]), logs


def to_device(batch: dict, device: torch.device) -> dict:
    """The batch's tensors on this process's device (its GPU under accelerate), as accelerate's own
    dataloader delivers them, so that LeRobot's device step keeps them there."""
    return {k: v.to(device, non_blocking=True) if isinstance(v, torch.Tensor) else v for k, v in batch.items()}


def train(cfg, torch_threads: int | None = None) -> Path:
    from lerobot.common.train_utils import get_step_checkpoint_dir, save_checkpoint, update_last_checkpoint
    from lerobot.datasets.lerobot_dataset import LeRobotDatasetMetadata
    from lerobot.optim.factory import make_optimizer_and_scheduler
    from lerobot.policies import make_policy, make_pre_post_processors
    from lerobot.scripts.lerobot_train import update_policy
    from lerobot.utils.logging_utils import AverageMeter, MetricsTracker
    from lerobot.utils.random_utils import set_seed
    from torch.utils.tensorboard import SummaryWriter

    from orca_lerobot.data.fast_dataset import FastWindowDataset
    from orca_lerobot.data.fingerprint import dataset_fingerprint, write_training_data

    cfg.validate()
    if torch_threads:
        torch.set_num_threads(torch_threads)
    if cfg.seed is not None:
        set_seed(cfg.seed)  # the same on every process: the same initial weights and data order
    out = Path(cfg.output_dir)
    if cfg.resume:
        raise NotImplementedError("train-pt does not resume; start from a checkpoint with --policy.path")
    accelerator = make_accelerator(cfg.policy)
    main_process, rank, world = accelerator.is_main_process, accelerator.process_index, accelerator.num_processes
    if out.exists() and any(out.iterdir()):
        raise FileExistsError(f"{out} exists and is not empty: choose another --output_dir")
    check_dataset(cfg.dataset.repo_id, cfg.dataset.root)
    accelerator.wait_for_everyone()  # every process has checked the output folder before the main one fills it
    meta = LeRobotDatasetMetadata(cfg.dataset.repo_id, root=cfg.dataset.root)
    dataset = FastWindowDataset(
        cfg.dataset.repo_id, cfg.dataset.root, resolve_delta_indices(cfg.policy, meta.features), cfg.dataset.episodes
    )
    global_batch = cfg.batch_size * world
    if global_batch > len(dataset):
        raise TrainDataError(
            f"--batch_size {cfg.batch_size} x {world} processes = {global_batch} is more than the "
            f"{len(dataset)} frames of --dataset.root {cfg.dataset.root}"
        )
    if main_process and world > 1:
        state = accelerator.state
        print(
            f"train-pt: {world} processes ({state.distributed_type.value}, backend {state.backend}), batch "
            f"{cfg.batch_size} per process = global batch {global_batch}",
            flush=True,
        )
    policy = make_policy(cfg=cfg.policy, ds_meta=dataset.meta)
    kwargs = {} if cfg.policy.pretrained_path else {"dataset_stats": dataset.meta.stats}
    pre, post = make_pre_post_processors(policy_cfg=cfg.policy, pretrained_path=cfg.policy.pretrained_path, **kwargs)
    optimizer, scheduler = make_optimizer_and_scheduler(cfg, policy)
    amp = autocast_dtype(cfg.policy)
    policy, optimizer = accelerator.prepare(policy, optimizer)
    metrics = {k: AverageMeter(k, ":.3f") for k in ("loss", "grad_norm", "lr", "update_s", "dataloading_s")}
    tracker = MetricsTracker(cfg.batch_size, dataset.num_frames, dataset.num_episodes, metrics, accelerator=accelerator)
    tb, curve, writer = None, None, None
    data_fp = dataset_fingerprint(cfg.dataset.root) if main_process and cfg.dataset.root else None
    if main_process:
        out.mkdir(parents=True, exist_ok=True)
        tb = SummaryWriter(str(out / "tensorboard"))
        curve = (out / "loss_curve.csv").open("w", newline="")
    rng = np.random.default_rng(cfg.seed or 0)
    order = rng.permutation(len(dataset))
    cursor, t0 = 0, time.perf_counter()
    bar = tqdm(range(1, cfg.steps + 1), desc="train-pt", unit="step", disable=not main_process)
    for step in bar:
        t_data = time.perf_counter()
        if cursor + global_batch > len(order):  # a new epoch: reshuffle (the same on every process)
            order, cursor = rng.permutation(len(dataset)), 0
        rows = shard_rows(order, cursor, cfg.batch_size, rank, world)
        batch = pre(to_device(dataset.batch(rows), accelerator.device))
        cursor += global_batch
        tracker.dataloading_s = time.perf_counter() - t_data
        with torch.autocast(accelerator.device.type, dtype=amp or torch.bfloat16, enabled=amp is not None):
            tracker, logs = update_policy(
                tracker, policy, batch, optimizer, cfg.optimizer.grad_clip_norm, accelerator, scheduler
            )
        loss, logs = mean_over_processes(accelerator, float(tracker.loss.val), logs)
        check_loss(step, loss, logs)  # the same numbers on every process: all stop together
        if main_process and (step % max(1, cfg.log_freq) == 0 or step == cfg.steps):
            row = {
                "step": step,
                "wall_s": round(time.perf_counter() - t0, 2),
                "loss": round(loss, 5),
                **{k: round(float(v), 5) for k, v in logs.items()},
            }
            for k, v in row.items():
                if k != "step":
                    tb.add_scalar(f"train/{k}", v, step)
            if writer is None:
                writer = csv.DictWriter(curve, fieldnames=list(row))
                writer.writeheader()
            writer.writerow(row)
            curve.flush()
            bar.set_postfix(loss=f"{loss:.4f}", smp_s=f"{global_batch * step / (time.perf_counter() - t0):.0f}")
        if cfg.save_checkpoint and (step % cfg.save_freq == 0 or step == cfg.steps):
            if main_process:
                ckpt = get_step_checkpoint_dir(out, cfg.steps, step)
                save_checkpoint(ckpt, step, cfg, accelerator.unwrap_model(policy), optimizer, scheduler, pre, post)
                write_training_data(ckpt / PRETRAINED_MODEL_DIR, cfg.dataset.repo_id, cfg.dataset.root, data_fp)
                update_last_checkpoint(ckpt)
            accelerator.wait_for_everyone()
    if main_process:
        curve.close()
        tb.close()
    accelerator.wait_for_everyone()
    logging.info("train-pt done: %s", out)
    return last_pretrained(out)


def main(argv: list[str]) -> None:
    """Parse ``argv`` exactly as ``lerobot-train`` does (draccus, ``--config_path``, plugins)."""
    import sys

    from lerobot.configs import parser
    from lerobot.configs.train import TrainPipelineConfig
    from lerobot.utils.import_utils import register_third_party_plugins

    register_third_party_plugins()
    sys.argv = [sys.argv[0], *argv]

    @parser.wrap()
    def _run(cfg: TrainPipelineConfig) -> None:
        from accelerate import PartialState

        path = train(cfg)
        if PartialState().is_main_process:  # once, not once per process
            print(f"policy: {path}")

    _run()
