"""``orca-lerobot ship-policy``: a PPO run's exported policy into ``policies/<name>`` with its card.

The card holds only measured numbers: the paper's protocol (3 trials x 60 s, +1.5 rad/s about z)
on the 55 mm and 65 mm cubes, run here, the learning curve, the training budget and the commands
that made each number.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

from orca_lerobot.eval.evaluate import evaluate_policy
from orca_lerobot.eval.harness import format_metrics, mean_pm_std

TITLES = {"teacher": "Teacher (privileged PPO)", "proprio": "Proprio-PPO", "extero": "Extero-PPO"}
CONFIGS = {
    "teacher": "configs/teacher.yaml",
    "proprio": "configs/proprio_ppo.yaml",
    "extero": "configs/extero_ppo.yaml",
}


def ship(run_dir: str | Path, out: str | Path, trials: int = 3, seconds: float = 60.0, seed: int = 0) -> Path:
    run_dir, out = Path(run_dir), Path(out)
    src = run_dir / "policy"
    if not (src / "config.json").is_file():
        raise FileNotFoundError(f"{src}/config.json not found: train (or resume) the run so that it exports")
    out.mkdir(parents=True, exist_ok=True)
    for f in ("config.json", "model.safetensors"):
        shutil.copy2(src / f, out / f)
    for f in ("learning_curve.csv", "throughput.json"):
        if (run_dir / f).exists():
            shutil.copy2(run_dir / f, out / f)
    if (out / "learning_curve.csv").exists():
        plot_learning_curve(out / "learning_curve.csv", out / "learning_curve.png")
    cfg = json.loads((out / "config.json").read_text())
    results = {}
    for cube in (55, 65):
        results[cube] = evaluate_policy(
            out, cube_size_mm=cube, trials=trials, seconds=seconds, seed=seed, speed=1.5, progress=False
        )
    (out / "eval.json").write_text(json.dumps(results, indent=2) + "\n")
    (out / "README.md").write_text(card(out, run_dir, cfg, results, trials, seconds, seed))
    return out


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
    a.set_ylabel("eval RPM (+1.5 rad/s, 55 mm)")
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
        f"## Evaluation (simulation; deterministic actions, {trials} trials x {seconds:g} s, +1.5 rad/s about +z, "
        f"domain randomization and sensor models on, seed {seed})",
        "",
        "| cube | RPM | RA (%) | DFSR (%) | DC |",
        "|---|---|---|---|---|",
    ]
    for cube, r in results.items():
        lines.append(f"| {cube} mm | " + " | ".join(mean_pm_std(r, k) for k in ("rpm", "ra", "dfsr", "dc")) + " |")
    lines += [
        "",
        "Commands:",
        "",
        "```bash",
        f"orca-lerobot evaluate --policy {out} --cube 55 --trials {trials} --seconds {seconds:g} --seed {seed}",
        f"orca-lerobot evaluate --policy {out} --cube 65 --trials {trials} --seconds {seconds:g} --seed {seed}",
        f"orca-lerobot train-teacher --config {CONFIGS[actor]} --run_dir={run_dir} --resume  # continue training",
        "```",
        "",
        "Summary: " + "; ".join(f"{cube} mm: {format_metrics(r)}" for cube, r in results.items()),
        "",
    ]
    return "\n".join(lines)
