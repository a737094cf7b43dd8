"""``orca-lerobot ship-policy --run POS_RUN --run NEG_RUN --out policies/teacher``: the general
teacher as a pair of direction specialists (rollout.pair_policy.DirectionPairPolicy), with its card;
``--large_run`` and ``--slow_run`` add members for the larger cubes and the slower commands.

The card holds only measured numbers: each cell of the teacher issue's targets under the
evaluation protocol (32 trials x 60 s, seeds never trained on, 95% bootstrap intervals), both
learning curves in one figure, and the commands that made each number.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

from orca_lerobot.eval.cache import CACHE_DIR
from orca_lerobot.protocol import PROTOCOL, EvalProtocol
from orca_lerobot.rollout.load import check_finite_weights
from orca_lerobot.rollout.pair_policy import PAIR_MEMBERS, export_pair
from orca_lerobot.ship.common import eval_section, evaluate_targets, summary_line
from orca_lerobot.teacher.resume_command import overrides, resume_command

# The config each specialist trains from (``--resume`` continues its run).
# A resume command is the run's config relative to the file, so any file gives the right run.
CONFIGS = {"pos": "configs/teacher.yaml", "neg": "configs/teacher_neg_fingers.yaml"}
SIZE_CONFIG = "configs/teacher_large_cubes.yaml"  # the cube-size specialists' recipe
SIGN_NAMES = {"pos": "+z", "neg": "-z"}


def training_aids(run_dir: Path) -> str:
    """What a run's training did beyond the task, from its exported config: the joint lock and the
    finger-sweep shaping (both training only), or an empty string."""
    cfg = train_config(run_dir)
    aids = []
    if cfg.get("lock_joints"):
        until, std = cfg.get("lock_iterations"), cfg.get("lock_release_std")
        when = "throughout" if until is None else f"until iteration {until}"
        if until is not None and std is not None:
            when += f", then explored at std {std}"
        aids.append(f"{', '.join(cfg['lock_joints'])} held at home {when} (teacher/joint_lock.py)")
    tracking = cfg.get("speed_tracking") or {}
    if float(tracking.get("weight", 0.0)) > 0:
        aids.append(
            f"a speed-tracking term at weight {tracking['weight']:g}, sigma {tracking['sigma']:g} rad/s, on the yaw "
            f"rate low-passed over {tracking['tau_s']:g} s (teacher/speed_tracking.py)"
        )
    sweep = cfg.get("finger_sweep") or {}
    if float(sweep.get("weight", 0.0)) > 0:
        aids.append(
            f"a finger-sweep shaping term at weight {sweep['weight']:g}, faded out over iterations "
            f"{sweep['fade_start']}-{sweep['fade_end']} (teacher/finger_sweep.py)"
        )
    return "; ".join(aids)


def train_config(run_dir: Path) -> dict:
    """A run's training config, as its export wrote it."""
    return json.loads((run_dir / "policy" / "config.json").read_text())["train_config"]


def trained_sizes(run_dir: Path) -> str:
    """The cube sizes a run trained on, from its exported config ("58-68 mm")."""
    sim = train_config(run_dir).get("sim", {})
    sizes = sim.get("cube_size_range_mm") or [sim.get("cube_size_mm", "?")]
    return "-".join(f"{v:g}" if isinstance(v, int | float) else str(v) for v in sizes) + " mm"


def trained_speeds(run_dir: Path) -> str:
    """The commanded speeds a run trained on, from its exported config ("0.45-1.3 rad/s")."""
    low, high = train_config(run_dir)["sim"]["task"]["command"]["speed_range"]
    return f"{low:g}-{high:g} rad/s"


def size_member(sign: str, floor_mm: float) -> str:
    """The pair's sub-folder of a cube-size specialist: its sign and its smallest cube."""
    return f"{sign}_{floor_mm:g}mm"


def speed_member(sign: str, ceiling: float, floor_mm: float = 0.0) -> str:
    """The pair's sub-folder of a slow-command specialist: its sign, its smallest cube (when it has
    one) and its fastest command."""
    return f"{size_member(sign, floor_mm) if floor_mm > 0 else sign}_upto{ceiling:g}"


def run_direction(run_dir: Path) -> str:
    """``pos`` or ``neg``: the sign a train-teacher run was trained on (its exported config)."""
    command = train_config(run_dir)["sim"]["task"]["command"]
    if command.get("random_sign"):
        raise ValueError(f"{run_dir}: trained with a random sign; a direction pair needs one run per sign")
    return "pos" if int(command.get("direction", 1)) > 0 else "neg"


def ship_pair(
    runs: list[str | Path],
    out: str | Path,
    protocol: EvalProtocol = PROTOCOL,
    cache_dir: Path = CACHE_DIR,
    sized: list[tuple[str | Path, float]] | None = None,
    slow: list[tuple[str | Path, float, float]] | None = None,
) -> Path:
    """``sized``: more train-teacher runs, each with the smallest cube (mm) it takes for its sign;
    ``slow``: more runs, each with the fastest command (rad/s) it takes for its sign and the
    smallest cube (mm; 0: every cube)."""
    runs = [Path(r) for r in runs]
    by_member = {run_direction(r): r for r in runs}
    if set(by_member) != set(PAIR_MEMBERS):
        raise ValueError(f"--run: need one +z and one -z train-teacher run, got {[str(r) for r in runs]}")
    floors = {}
    for run, floor in sized or []:
        if not float(floor) > 0:
            raise ValueError(f"--large_from_mm: a cube-size specialist's smallest cube must be > 0 mm, got {floor}")
        name = size_member(run_direction(Path(run)), float(floor))
        if name in floors:
            raise ValueError(f"--large_run: two {name} specialists (one run per sign and floor)")
        by_member[name], floors[name] = Path(run), float(floor)
    ceilings, slow_floors = {}, {}
    for run, ceiling, floor in slow or []:
        if not 0 < float(ceiling) < float("inf"):
            raise ValueError(
                f"--slow_max_speed: a slow-command specialist's fastest command must be > 0, got {ceiling}"
            )
        floor = float(floor)
        if not 0 <= floor < float("inf"):
            raise ValueError(f"--slow_from_mm: a slow-command specialist's smallest cube must be >= 0 mm, got {floor}")
        name = speed_member(run_direction(Path(run)), float(ceiling), floor)
        if name in by_member:
            raise ValueError(f"--slow_run: two {name} specialists (one run per sign, floor and ceiling)")
        by_member[name], ceilings[name], slow_floors[name] = Path(run), float(ceiling), floor
    for r in by_member.values():
        check_finite_weights(r / "policy")  # before anything is written at out
    out = Path(out)
    meta = {"runs": {k: str(v) for k, v in by_member.items()}}
    large = {name: (by_member[name] / "policy", floor) for name, floor in floors.items()}
    slower = {name: (by_member[name] / "policy", c, slow_floors[name]) for name, c in ceilings.items()}
    export_pair(by_member["pos"] / "policy", by_member["neg"] / "policy", out, meta, large=large, slow=slower)
    for member, run in by_member.items():
        for f in ("learning_curve.csv", "throughput.json"):
            if (run / f).exists():
                (out / member / f).write_bytes((run / f).read_bytes())
    plot_curves({m: out / m / "learning_curve.csv" for m in by_member}, out / "learning_curve.png", floors, ceilings)
    cells = evaluate_targets(out, protocol, cache_dir)
    (out / "README.md").write_text(card(out, by_member, cells, protocol, floors, ceilings, slow_floors))
    return out


def plot_curves(
    curves: dict[str, Path],
    png: Path,
    floors: dict[str, float] | None = None,
    ceilings: dict[str, float] | None = None,
) -> Path:
    """Each specialist's evaluation RPM in its own direction (55, 45, 65 mm) and drops, by wall time;
    ``floors`` / ``ceilings``: the smallest cube of each cube-size member and the fastest command of
    each slow-command member, for their labels."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 3.6))
    for member, path in curves.items():
        if not path.exists():
            continue
        sign = member.split("_")[0]
        floor = (floors or {}).get(member)
        ceiling = (ceilings or {}).get(member)
        label = SIGN_NAMES[sign] + (f" (cubes from {floor:g} mm)" if floor else "")
        label += f" (commands up to {ceiling:g} rad/s)" if ceiling else ""
        rows = [r for r in csv.DictReader(path.open()) if r.get("eval_rpm")]
        t = [float(r["wall_minutes"]) for r in rows]
        own = "eval_rpm" if sign == "pos" else "eval_rpm_neg"
        for col, style, cube in ((own, "-", 55), ("eval_rpm_45", ":", 45), ("eval_rpm_65", "--", 65)):
            ys = [(float(r[col]) if r.get(col) else float("nan")) for r in rows]
            a.plot(t, ys, style, label=f"{label} {cube} mm")
        general = [float(r["wall_minutes"]) for r in rows if r.get("eval_rpm_45")]
        if general and general[0] > t[0]:  # a run that continued an earlier task's run
            a.axvline(general[0], color="grey", lw=0.8)
            a.annotate("general task from here", (general[0], 0.5), fontsize=7, color="grey")
        dc = "eval_dc" if sign == "pos" else "eval_dc_neg"
        b.plot(t, [(float(r[dc]) if r.get(dc) else float("nan")) for r in rows], label=f"{label} 55 mm")
    a.set_xlabel("wall minutes (one CPU core each)")
    a.set_ylabel("eval RPM, own direction (8 x 20 s)")
    a.legend(fontsize=7)
    b.set_xlabel("wall minutes")
    b.set_ylabel("eval drops per 20 s trial")
    b.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    plt.close(fig)
    return png


def member_config(name: str, floors: dict[str, float], run: Path) -> str:
    """The recipe a member's run trains from: of the teacher configs, the one its training config
    differs from in the fewest flags (a slow member can be a cube-size run, a larger-cube member a
    -z run); on a tie, its role's (the +z cube-size recipe for a +z floor, else its sign's)."""
    sign = name.split("_")[0]
    role = SIZE_CONFIG if name in floors and sign == "pos" else CONFIGS[sign]
    cfg = train_config(run)
    return min(dict.fromkeys((role, *CONFIGS.values(), SIZE_CONFIG)), key=lambda c: len(overrides(c, cfg)))


def members_by_run(runs: dict[str, Path]) -> dict[Path, list[str]]:
    """Each run with the members it serves, in the members' order: one run can serve several (a slow
    member repeated at each larger-cube floor)."""
    grouped: dict[Path, list[str]] = {}
    for name, run in runs.items():
        grouped.setdefault(Path(run), []).append(name)
    return grouped


def members_of_one_run(names: list[str]) -> str:
    """The card's subject for one run's members: "The -z specialist's", "`neg_50mm`'s", or
    "`a` and `b` share one run; its"."""
    labels = [f"the {SIGN_NAMES[n]} specialist" if n in PAIR_MEMBERS else f"`{n}`" for n in names]
    if len(labels) == 1:
        return labels[0][0].upper() + labels[0][1:] + "'s"
    joined = ", ".join(labels[:-1]) + " and " + labels[-1]
    return joined[0].upper() + joined[1:] + " share one run; its"


def card(
    out: Path,
    runs: dict[str, Path],
    cells: dict,
    protocol: EvalProtocol,
    floors: dict[str, float],
    ceilings: dict[str, float] | None = None,
    slow_floors: dict[str, float] | None = None,
) -> str:
    """``slow_floors``: the smallest cube of each slow-command member (absent or 0: every cube)."""
    ceilings, slow_floors = ceilings or {}, slow_floors or {}
    by_run = members_by_run(runs)
    # one recipe per run (its first member's role breaks a tie), so a run serving several members
    # is named and resumed one way
    recipe = {run: member_config(names[0], floors, run) for run, names in by_run.items()}
    lines = [
        "# Teacher (privileged PPO): a pair of direction specialists, ORCA v1 cube rotation about z (MuJoCo)",
        "",
        "Two rsl_rl PPO actors with the paper's 81-D privileged observation, one per command sign "
        f"(`pos`: {runs['pos']}, `neg`: {runs['neg']}); each env's action comes from the specialist of "
        "its command's sign (`orca_rsl_rl_pair`). Training: cubes 45-65 mm drawn per env, commands "
        "0.5-1.5 rad/s, domain randomization, the hand's command path (EMA, 0.3 rad/tick), 0-1 step "
        f"latency, random pushes ({CONFIGS['pos']}, {CONFIGS['neg']}).",
        *[
            f"Cubes from {floor:g} mm with a {SIGN_NAMES[name.split('_')[0]]} command go to another actor, "
            f"`{name}` ({runs[name]}, {recipe[Path(runs[name])]}, trained on {trained_sizes(runs[name])} cubes): "
            "the pair routes each env by its goal's p*_z, which carries the cube's size."
            for name, floor in floors.items()
        ],
        *[
            f"Commands up to {ceiling:g} rad/s with a {SIGN_NAMES[name.split('_')[0]]} command, on cubes "
            + (f"from {slow_floors[name]:g} mm up, " if slow_floors.get(name) else "")
            + f"below every larger-cube floor, go to `{name}` ({runs[name]}, {recipe[Path(runs[name])]}, trained "
            f"on {trained_sizes(runs[name])} cubes and {trained_speeds(runs[name])} commands): the pair routes each "
            "env by its goal's |omega*_z| and p*_z."
            for name, ceiling in ceilings.items()
        ],
        *[
            f"{members_of_one_run(names)} training only: {aids}."
            for run, names in by_run.items()
            if (aids := training_aids(run))
        ],
        "",
        "![learning curves](learning_curve.png)",
        "",
        *eval_section(cells, out, protocol),
        "",
        summary_line(cells),
        "",
        "Continue training, then ship again (one command per run; each needs its run's `checkpoint.safetensors`: "
        "`runs/` is local state, and git keeps only some members' checkpoints, force-added):",
        "",
        "```bash",
        *(resume_command(recipe[run], run, train_config(run)) for run in by_run),
        "```",
        "",
    ]
    return "\n".join(lines)
