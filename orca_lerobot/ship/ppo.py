"""A PPO run of ``train-teacher`` (its exported ``policy/``) into ``policies/<name>`` with its card.

The card holds only measured numbers: the protocol on the 55 mm and 65 mm cubes (ship.common),
the training curve, the training budget and the commands that made each number.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

from orca_lerobot.protocol import PROTOCOL
from orca_lerobot.rollout.load import check_finite_weights
from orca_lerobot.ship.common import eval_commands, eval_section, evaluate_cubes, summary_line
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
    trials: int = PROTOCOL.trials,
    seconds: float = PROTOCOL.seconds,
    seed: int = PROTOCOL.seed,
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
    results = evaluate_cubes(out, trials, seconds, seed)
    (out / "README.md").write_text(card(out, run_dir, cfg, results, trials, seconds, seed))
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


def card(out: Path, run_dir: Path, cfg: dict, results: dict, trials: int, seconds: float, seed: int) -> str:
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
        *eval_section(results, trials, seconds, seed),
        "",
        "Commands:",
        "",
        "```bash",
        *eval_commands(out, trials, seconds, seed),
        f"{resume_command(CONFIGS[actor], run_dir, tc)}  # continue training",
        "```",
        "",
        summary_line(results),
        "",
    ]
    return "\n".join(lines)
