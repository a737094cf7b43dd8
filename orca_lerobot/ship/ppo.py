"""A PPO run of ``train-teacher`` (its exported ``policy/``) into ``policies/<name>`` with its card.

The card holds only measured numbers: the issues' target cells under the protocol (ship.common),
the training curve, the training budget and the commands that made each number.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

from orca_lerobot.eval.cache import CACHE_DIR
from orca_lerobot.protocol import PROTOCOL, EvalProtocol
from orca_lerobot.rollout.load import check_finite_weights
from orca_lerobot.ship.common import eval_section, evaluate_targets, summary_line
from orca_lerobot.student.train import last_pretrained
from orca_lerobot.teacher.resume_command import resume_command

TITLES = {"teacher": "Teacher (privileged PPO)", "proprio": "Proprio-PPO", "extero": "Extero-PPO"}
CONFIGS = {
    "teacher": "configs/teacher.yaml",
    "proprio": "configs/proprio_ppo.yaml",
    "extero": "configs/extero_ppo.yaml",
}


def ship_ppo(
    run_dir: str | Path,
    out: str | Path,
    protocol: EvalProtocol = PROTOCOL,
    cache_dir: Path = CACHE_DIR,
) -> Path:
    """Ship a train-teacher run (its exported ``run_dir/policy``) into ``out``."""
    run_dir, out = Path(run_dir), Path(out)
    src = run_dir / "policy"
    if not (src / "config.json").is_file():
        raise FileNotFoundError(
            f"neither {src}/config.json (a train-teacher run: train or resume it so that it exports) nor "
            f"{last_pretrained(run_dir)}/config.json (a train-pt output folder) found"
        )
    check_finite_weights(src)  # before anything is written at out
    out.mkdir(parents=True, exist_ok=True)
    for f in ("config.json", "model.safetensors"):
        shutil.copy2(src / f, out / f)
    for f in ("learning_curve.csv", "throughput.json"):
        if (run_dir / f).exists():
            shutil.copy2(run_dir / f, out / f)
    if (out / "learning_curve.csv").exists():
        plot_learning_curve(out / "learning_curve.csv", out / "learning_curve.png")
    cfg = json.loads((out / "config.json").read_text())
    cells = evaluate_targets(out, protocol, cache_dir)
    (out / "README.md").write_text(card(out, run_dir, cfg, cells, protocol))
    return out


# ---------------------------------------------------------------------------------------------- PPO
def plot_learning_curve(csv_path: Path, png: Path) -> Path:
    """Eval RPM and DFSR against wall minutes and env steps: what a person looks at first."""
    import csv

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = [r for r in csv.DictReader(csv_path.open()) if r.get("eval_rpm")]
    minutes = [float(r["wall_minutes"]) for r in rows]
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 3.4))
    a.plot(minutes, [float(r["eval_rpm"]) for r in rows], marker=".")
    a.set_xlabel("wall minutes (2 CPU cores)")
    a.set_ylabel(f"eval RPM (+{PROTOCOL.speed:g} rad/s, {PROTOCOL.cube_size_mm:g} mm)")
    b.plot(
        [int(r["env_steps"]) / 1e6 for r in rows], [float(r["eval_dfsr"]) for r in rows], marker=".", color="tab:green"
    )
    b.set_xlabel("env steps (millions)")
    b.set_ylabel("eval DFSR (%)")
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    plt.close(fig)
    return png


def card(out: Path, run_dir: Path, cfg: dict, cells: dict, protocol: EvalProtocol) -> str:
    actor = cfg["actor"]
    tc = cfg.get("train_config", {})
    lines = [
        f"# {TITLES.get(actor, actor)}: ORCA v1 cube rotation about z (MuJoCo)",
        "",
        f"rsl_rl PPO actor (MLP {tc.get('ppo', {}).get('actor_hidden_dims')}, ELU, empirical observation "
        f"normalization), observation groups {list(cfg['group_dims'])} ({sum(cfg['group_dims'].values())}-D).",
        f"Trained {cfg['iteration'] + 1} iterations, {cfg['env_steps'] / 1e6:.1f}M env steps, "
        f"{cfg['wall_minutes']:.0f} min on 2 CPU cores (config: `{run_dir}`; curve: `learning_curve.csv`).",
        "",
        "![learning curve](learning_curve.png)",
        "",
        *eval_section(cells, out, protocol),
        "",
        summary_line(cells),
        "",
        "Commands:",
        "",
        "```bash",
        f"{resume_command(CONFIGS[actor], run_dir, tc)}  # continue training",
        "```",
        "",
    ]
    return "\n".join(lines)
