"""Shipping a ``train-pt`` output folder: ``orca-lerobot ship-policy --run outputs/train/<name> --out policies/<name>``.

The run's ``checkpoints/last/pretrained_model`` files are copied flat into the policy folder, so
that ``lerobot-eval --policy.path=policies/<name>``, ``PTPolicy.from_pretrained`` and
``orca-lerobot evaluate`` read it as they read the run; ``loss_curve.csv`` comes along and is
plotted.  The card (``README.md``) is written from measured things only: the dataset's own
``meta/info.json``, the run's ``train_config.json`` and loss curve, and the evaluation that
``orca_lerobot.ship.ppo`` runs for every shipped policy.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import shutil
from pathlib import Path

from orca_lerobot.data.fingerprint import read_training_data
from orca_lerobot.eval.cache import CACHE_DIR
from orca_lerobot.protocol import PROTOCOL, EvalProtocol
from orca_lerobot.rollout.load import check_finite_weights
from orca_lerobot.ship.common import TARGET_KEYS, eval_section, evaluate_targets, summary_line
from orca_lerobot.student.train import last_pretrained, last_step
from orca_lerobot.student.variants import VARIANT_KEYS, variant_name, variant_title

# PTConfig fields that say nothing about the training (where it runs, hub metadata, features)
NOT_FLAGS = {
    "type",
    "device",
    "push_to_hub",
    "repo_id",
    "private",
    "tags",
    "license",
    "pretrained_path",
    "pretrained_revision",
    "use_peft",
    "input_features",
    "output_features",
    "normalization_mapping",
}


def is_pt_run(run_dir: str | Path) -> bool:
    """A ``train-pt`` (or ``lerobot-train``) output folder whose last checkpoint is a ``pt`` policy."""
    cfg = last_pretrained(run_dir) / "config.json"
    return cfg.is_file() and json.loads(cfg.read_text()).get("type") == "pt"


def ship_pt(
    run_dir: str | Path,
    out: str | Path,
    protocol: EvalProtocol = PROTOCOL,
    cache_dir: Path = CACHE_DIR,
) -> Path:
    run_dir, out = Path(run_dir), Path(out)
    src = last_pretrained(run_dir)
    if not is_pt_run(run_dir):
        raise FileNotFoundError(f"{src}/config.json (type pt) not found: not a train-pt output folder")
    check_finite_weights(src)  # weights and normalization stats, before anything is written at out
    out.mkdir(parents=True, exist_ok=True)
    for f in sorted(src.iterdir()):  # config, weights, processors (json + safetensors), train_config
        if f.is_file() and f.suffix in (".json", ".safetensors"):
            shutil.copy2(f, out / f.name)
    curve = run_dir / "loss_curve.csv"
    rows: list[dict[str, str]] = []
    for stale in ("loss_curve.csv", "loss_curve.png"):  # of an earlier ship into the same folder
        (out / stale).unlink(missing_ok=True)
    if curve.is_file():
        shutil.copy2(curve, out / "loss_curve.csv")
        rows = read_curve(out / "loss_curve.csv")
        if rows:
            plot_loss_curve(rows, out / "loss_curve.png")
    steps = last_step(run_dir)
    cells = evaluate_targets(out, protocol, cache_dir)
    train_cfg = json.loads((out / "train_config.json").read_text()) if (out / "train_config.json").is_file() else {}
    policy_cfg = json.loads((out / "config.json").read_text())
    text = card(out, run_dir, policy_cfg, train_cfg, rows, steps, cells, protocol)
    (out / "README.md").write_text(text)
    return out


# ---------------------------------------------------------------------------------------------- the loss curve
def read_curve(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def loss_columns(rows: list[dict[str, str]]) -> list[str]:
    return [k for k in rows[0] if k.startswith("loss")] if rows else []


def plot_loss_curve(rows: list[dict[str, str]], png: Path) -> Path:
    """Every loss term against the training step, log y."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    for key in loss_columns(rows):
        pts = [(int(r["step"]), float(r[key])) for r in rows if r.get(key) and float(r[key]) > 0]
        if pts:
            ax.plot(*zip(*pts, strict=True), label=key, lw=2.0 if key == "loss" else 1.2)
    ax.set_yscale("log")
    ax.set_xlabel("training step")
    ax.set_ylabel("loss (train batch)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, which="both")
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    plt.close(fig)
    return png


# ---------------------------------------------------------------------------------------------- describing the run
def report_name(policy_cfg: dict) -> str | None:
    """The report's name for this variant: the ``configs/pt/<name>.yaml`` that defines it, if any."""
    return variant_name(policy_cfg)


def _flag_value(v) -> str:
    if isinstance(v, bool):
        return str(v).lower()
    if isinstance(v, float):
        return f"{v:g}"
    return str(v)


def _pt_defaults() -> dict:
    from orca_lerobot.policies.pt.configuration_pt import PTConfig

    return {f.name: f.default for f in dataclasses.fields(PTConfig) if f.default is not dataclasses.MISSING}


def train_command(train_cfg: dict) -> str:
    """``orca-lerobot train-pt`` with the flags of ``train_config.json`` that made the run."""
    pol, ds = train_cfg.get("policy", {}), train_cfg.get("dataset", {})
    start = f"--policy.path={pol['pretrained_path']}" if pol.get("pretrained_path") else "--policy.type=pt"
    flags = [start, *(f"--policy.{k}={_flag_value(pol[k])}" for k in VARIANT_KEYS if k in pol)]
    defaults = _pt_defaults()
    for k, v in pol.items():  # architecture, loss weights, optimizer: where the run departs from PTConfig
        if k in NOT_FLAGS or k in VARIANT_KEYS or isinstance(v, dict | list) or k not in defaults:
            continue
        if k == "optimizer_lr" or v != defaults[k]:
            flags.append(f"--policy.{k}={_flag_value(v)}")
    flags.append(f"--dataset.repo_id={ds.get('repo_id')}")
    if ds.get("root"):
        flags.append(f"--dataset.root={ds['root']}")
    if ds.get("episodes"):
        flags.append(f"--dataset.episodes=[{','.join(map(str, ds['episodes']))}]")
    for k in ("steps", "batch_size", "seed"):
        if train_cfg.get(k) is not None:
            flags.append(f"--{k}={train_cfg[k]}")
    if pol.get("device"):
        flags.append(f"--policy.device={pol['device']}")
    if train_cfg.get("output_dir"):
        flags.append(f"--output_dir={train_cfg['output_dir']}")
    return "orca-lerobot train-pt " + " ".join(flags)


def dataset_line(train_cfg: dict, trained_on: dict | None = None) -> str:
    """The dataset, its size and (``trained_on``: train-pt's ``dataset.json``) the content fingerprint."""
    ds = train_cfg.get("dataset", {})
    root = ds.get("root")
    text = f"`{ds.get('repo_id')}` at `{root}`" if root else f"`{ds.get('repo_id')}` (Hugging Face cache)"
    info = Path(root) / "meta" / "info.json" if root else None
    if info is not None and info.is_file():
        meta = json.loads(info.read_text())
        text += (
            f": {meta.get('total_episodes')} episodes, {meta.get('total_frames')} frames at {meta.get('fps')} fps "
            "(its `meta/info.json`)"
        )
    if ds.get("episodes"):
        text += f"; {len(ds['episodes'])} of its episodes used"
    if trained_on and trained_on.get("fingerprint"):
        text += f"; content fingerprint `{trained_on['fingerprint']}` when it trained (`dataset.json`)"
    return text


def _count(n, what: str) -> str:
    return f"{n} {what}" + ("" if n == 1 else "s")


def n_parameters(weights: Path) -> int | None:
    if not weights.is_file():
        return None
    from safetensors import safe_open

    with safe_open(str(weights), "pt") as f:
        return sum(math.prod(f.get_slice(k).get_shape()) for k in f.keys())


def architecture_line(policy_cfg: dict, weights: Path) -> str:
    enc = policy_cfg.get("encoder", "transformer")
    if enc == "transformer":
        net = (
            f"Transformer encoder ({_count(policy_cfg.get('n_encoder_layers'), 'layer')}, "
            f"d_model {policy_cfg.get('dim_model')}, "
            f"{policy_cfg.get('n_heads')} heads, feed-forward {policy_cfg.get('dim_feedforward')})"
        )
    elif enc == "lstm":
        net = f"LSTM encoder ({_count(policy_cfg.get('lstm_layers'), 'layer')}, hidden {policy_cfg.get('dim_model')})"
    else:
        net = f"MLP encoder (output {policy_cfg.get('dim_model')})"
    recon = (
        f"reconstruction heads on (object position, clean joint position and velocity; weights "
        f"{policy_cfg.get('lambda_obj')} / {policy_cfg.get('lambda_q')} / {policy_cfg.get('lambda_v')})"
        if policy_cfg.get("reconstruction", True)
        else "reconstruction loss off (behaviour cloning only)"
    )
    keys = ", ".join(f"`{k}`" for k in policy_cfg.get("input_features", {}))
    return (
        f"Proprioceptive Transformer student (LeRobot policy `pt`): inputs {keys} (nothing privileged), "
        f"window T = {policy_cfg.get('n_obs_steps')}, {net}, {recon}"
        + (
            f"; {n:,} numbers in `model.safetensors` (weights and target statistics)."
            if (n := n_parameters(weights)) is not None
            else "."
        )
    )


def final_losses(rows: list[dict[str, str]]) -> str:
    if not rows:
        return "no `loss_curve.csv` in the run"
    last = rows[-1]
    terms = ", ".join(f"{k} {float(last[k]):.4f}" for k in loss_columns(rows) if last.get(k))
    return f"{terms} (step {last['step']}, one training batch; `loss_curve.csv`)"


def lerobot_eval_command(out: Path, protocol: EvalProtocol) -> str:
    """``lerobot-eval`` on the protocol's 55 mm +z cell (``--env.cube_size_mm`` and the signed
    ``--env.speed`` choose another)."""
    p = protocol
    return (
        f"lerobot-eval --policy.path={out} --env.type=orca_cube --env.cube_size_mm={p.cube_size_mm:g} "
        f"--env.speed={p.signed_speed:g} --env.episode_seconds={p.seconds:g} --eval.n_episodes={p.trials} "
        f"--eval.batch_size={p.trials} --seed={p.seed} --env.metrics_log=outputs/eval/{out.name}.jsonl "
        "--policy.device=cpu"
    )


def card(
    out: Path,
    run_dir: Path,
    policy_cfg: dict,
    train_cfg: dict,
    rows: list[dict[str, str]],
    steps: int | None,
    cells: dict,
    protocol: EvalProtocol,
) -> str:
    name = report_name(policy_cfg)
    steps = steps if steps is not None else (int(rows[-1]["step"]) if rows else None)
    wall = float(rows[-1]["wall_s"]) if rows and rows[-1].get("wall_s") else math.nan
    wall_text = f"{wall:.0f} s" if wall < 120 else f"{wall / 60:.1f} min"
    pol = train_cfg.get("policy", {})
    budget = (
        f"Trained {steps} steps, batch {train_cfg.get('batch_size')}, AdamW lr {_flag_value(pol.get('optimizer_lr'))}"
        f" (weight decay {_flag_value(pol.get('optimizer_weight_decay'))})"
        + (f", {wall_text} of training wall time" if math.isfinite(wall) else "")
        + (f", fine-tuned from `{pol['pretrained_path']}`" if pol.get("pretrained_path") else ", from scratch")
        + f" (run: `{run_dir}`)."
    )
    lines = [
        f"# {variant_title(policy_cfg)}: ORCA v1 cube rotation about z (MuJoCo)",
        "",
        architecture_line(policy_cfg, out / "model.safetensors"),
        *([f"Report row: `{name}` (defined by `configs/pt/{name}.yaml`)."] if name else []),
        "",
        "## Training",
        "",
        f"- Dataset: {dataset_line(train_cfg, read_training_data(out))}.",
        f"- {budget}",
        f"- Final losses: {final_losses(rows)}.",
        "",
        "```bash",
        train_command(train_cfg),
        "```",
        "",
        *(["![loss curve](loss_curve.png)", ""] if (out / "loss_curve.png").exists() else []),
        *eval_section(cells, out, protocol),
        "",
        summary_line(cells),
        "",
        "Commands (`lerobot-eval` runs the same env through LeRobot's own loop, with its own seeding, and logs "
        "each episode's metrics to the jsonl file):",
        "",
        "```bash",
        lerobot_eval_command(out, protocol),
        "```",
        "",
        "In Python: `PTPolicy.from_pretrained(...)` (`orca_lerobot.policies.pt.modeling_pt`) with "
        "`lerobot.policies.factory.make_pre_post_processors(config, pretrained_path=...)`.",
        "",
    ]
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------- reading it back
def shipped_summary(folder: str | Path) -> dict:
    """Steps, final loss and the RPM of each target cell of a shipped PT folder (None where absent)."""
    folder = Path(folder)
    rows = read_curve(folder / "loss_curve.csv") if (folder / "loss_curve.csv").is_file() else []
    ev = json.loads((folder / "eval.json").read_text()) if (folder / "eval.json").is_file() else {}
    return {
        "steps": int(rows[-1]["step"]) if rows else None,
        "loss": float(rows[-1]["loss"]) if rows else None,
        **{f"rpm_{k}": ev[k]["rpm"]["mean"] if k in ev else None for k in TARGET_KEYS},
        **{f"rpm_{k}_std": ev[k]["rpm"]["std"] if k in ev else None for k in TARGET_KEYS},
    }
