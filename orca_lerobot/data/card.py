"""The dataset card (README.md, the Hub's dataset page) of a dataset of the shared schema.

LeRobot builds its cards with ``create_lerobot_dataset_card`` (a ``huggingface_hub`` DatasetCard from
LeRobot's template, with ``meta/info.json`` as its structure section); ``push_to_hub`` regenerates one.
This module only fills the template's ``dataset_description`` from our metadata: the schema table,
how the data was made (source, cube sizes, actor/labeler, randomization and sensor parameters, from
the sidecar ``meta/orca_episodes.jsonl``), counts, and the command and config that made it.  The same
keyword arguments go to ``push_to_hub`` (:func:`card_kwargs`), so the card on the Hub is this card.

The command and config are kept in ``meta/orca_provenance.json`` (written with the first card), so
that a card regenerated later (a push, an aggregation) still says how the data was made.
"""

from __future__ import annotations

import dataclasses
import io
import json
from collections import Counter
from pathlib import Path

import numpy as np
import yaml

from orca_lerobot import schema

CARD = "README.md"
PROVENANCE = "meta/orca_provenance.json"
LICENSE = "apache-2.0"  # push_to_hub's default, so the local card and the Hub's agree
TAGS = ["orca-hand", "dexterous-manipulation", "in-hand-rotation"]

_JOINT = "rad"
UNITS: dict[str, str] = {
    "observation.joint_pos": _JOINT,
    "observation.joint_vel": "rad/s",
    "observation.motor_pos": _JOINT,
    "observation.motor_vel": "rad/s",
    "observation.prev_action": _JOINT,
    "observation.prev_command": _JOINT,
    "observation.goal": "rad/s (omega), m (target)",
    "action": _JOINT,
    schema.PRIVILEGED_PREFIX + "object_pos": "m",
    schema.PRIVILEGED_PREFIX + "object_quat": "unit quaternion",
    schema.PRIVILEGED_PREFIX + "joint_pos": _JOINT,
    schema.PRIVILEGED_PREFIX + "joint_vel": "rad/s",
    "timestamp": "s",
}
MEANING: dict[str, str] = {
    "observation.joint_pos": "joint encoders (wrist: motor estimate)",
    "observation.joint_vel": "joint encoders, differenced at 20 Hz",
    "observation.motor_pos": "joint angle inferred from the motors",
    "observation.motor_vel": "motor estimate, differenced at 20 Hz",
    "observation.prev_action": "previous policy output (joint targets)",
    "observation.prev_command": "previous command sent (after the EMA filter)",
    "observation.goal": "command [omega*, p*]",
    "action": "joint targets (the label)",
    schema.PRIVILEGED_PREFIX + "object_pos": "cube position",
    schema.PRIVILEGED_PREFIX + "object_quat": "cube orientation",
    schema.PRIVILEGED_PREFIX + "joint_pos": "noise-free joint positions",
    schema.PRIVILEGED_PREFIX + "joint_vel": "noise-free joint velocities",
}


def read_provenance(root: str | Path) -> dict:
    path = Path(root) / PROVENANCE
    return json.loads(path.read_text()) if path.is_file() else {}


def config_text(config) -> str | None:
    """A config as YAML that ``--config`` reads back (draccus for dataclasses)."""
    if config is None or isinstance(config, str):
        return config
    if dataclasses.is_dataclass(config):
        import draccus

        out = io.StringIO()
        draccus.dump(config, out)
        return out.getvalue()
    return yaml.safe_dump(config, sort_keys=False)


def write_card(
    root: str | Path, repo_id: str, command: str | None = None, config=None, tool: str | None = None, **extra
) -> Path:
    """Write README.md into ``root`` (and the provenance, when given, for later cards)."""
    root = Path(root)
    provenance = read_provenance(root)
    given = {"tool": tool, "command": command, "config": config_text(config), **extra}
    provenance.update({k: v for k, v in given.items() if v is not None})
    if provenance:
        (root / PROVENANCE).write_text(json.dumps(provenance, indent=2) + "\n")
    card = build_card(root, repo_id)
    path = root / CARD
    path.write_text(str(card))
    return path


def build_card(root: str | Path, repo_id: str, license: str = LICENSE):
    """LeRobot's card for this dataset, with our description."""
    from lerobot.datasets.io_utils import load_info
    from lerobot.datasets.utils import create_lerobot_dataset_card

    info = load_info(Path(root))
    kwargs = card_kwargs(root)
    return create_lerobot_dataset_card(
        tags=kwargs.pop("tags"), dataset_info=info, license=license, repo_id=repo_id, **kwargs
    )


def card_kwargs(root: str | Path) -> dict:
    """Keyword arguments of ``create_lerobot_dataset_card`` / ``LeRobotDataset.push_to_hub``: ``tags``
    and the template's ``dataset_description``."""
    from lerobot.datasets.io_utils import load_info

    from orca_lerobot.data.episode_info import read_episode_info

    root = Path(root)
    info = load_info(root).to_dict()
    episodes = read_episode_info(root)
    provenance = read_provenance(root)
    kinds = sorted({source_kind(e) for e in episodes})
    tags = TAGS + [k for k in kinds if k != "unknown"] + (["mujoco"] if "simulation" in kinds else [])
    sections = [
        _intro(info, kinds),
        "### Counts\n\n" + counts(info, episodes),
        "### Schema\n\n" + schema_table(info["features"]),
        "### How it was made\n\n" + how_made(episodes, provenance),
        "### Command\n\n" + command_section(provenance),
    ]
    return {"tags": tags, "dataset_description": "\n\n".join(sections)}


def source_kind(row: dict) -> str:
    """simulation, mcap (a converted ROS 2 bag) or real, from a sidecar row."""
    source = str(row.get("source", ""))
    if source == "simulation":
        return "simulation"
    if source.endswith(".mcap") or "topics" in row:
        return "mcap"
    return "real" if source else "unknown"


def _intro(info: dict, kinds: list[str]) -> str:
    privileged = [k for k in info["features"] if schema.is_privileged(k)]
    what = ", ".join(kinds) if kinds else "unknown source"
    return (
        f"ORCA hand in-hand cube rotation ({what}), robot type `{info.get('robot_type')}`, {info['fps']} Hz, "
        f"in the shared schema of `orca_lerobot.schema` (orca-lerobot).  Joint vectors are 17 wide in the "
        f"joint table's order.  {len(privileged)} privileged key(s) (`observation.privileged.*`): reconstruction "
        "targets only, never a student's inputs.  Per-episode facts (cube size, randomized physics, sensor "
        f"parameters, actor/labeler, seeds) are in `{schema.EPISODE_INFO}`, one JSON row per episode."
    )


def counts(info: dict, episodes: list[dict]) -> str:
    frames, fps = info["total_frames"], info["fps"]
    seconds = frames / fps if fps else 0.0
    rows = [
        ("episodes", info["total_episodes"]),
        ("frames", frames),
        ("duration", f"{seconds:.0f} s ({seconds / 3600:.2f} h)"),
        ("tasks", info.get("total_tasks")),
    ]
    if episodes:
        lengths = np.array([e.get("length", 0) for e in episodes])
        rows.append(("episode length", f"{lengths.min()}-{lengths.max()} frames (mean {lengths.mean():.0f})"))
        ends = Counter(e["termination"] for e in episodes if "termination" in e)
        if ends:
            rows.append(("termination", ", ".join(f"{k}: {v}" for k, v in sorted(ends.items()))))
    return _table(["", ""], [(f"**{k}**", v) for k, v in rows])


def names_summary(names) -> str:
    if not names:
        return ""
    names = list(names.values())[0] if isinstance(names, dict) else list(names)
    if names == schema.JOINTS:
        return f"17 joints ({names[0]}, {names[1]}, ..., {names[-1]})"
    return ", ".join(map(str, names))


def schema_table(features: dict) -> str:
    rows = []
    for key, ft in features.items():
        rows.append(
            (
                f"`{key}`",
                ft["dtype"],
                "x".join(map(str, ft["shape"])),
                names_summary(ft.get("names")),
                UNITS.get(key, ""),
                "yes" if schema.is_privileged(key) else "",
                MEANING.get(key, ""),
            )
        )
    return _table(["key", "dtype", "shape", "names", "units", "privileged", "what"], rows)


def how_made(episodes: list[dict], provenance: dict) -> str:
    if not episodes:
        return f"No `{schema.EPISODE_INFO}` sidecar: nothing is known beyond `meta/info.json`."
    config = yaml.safe_load(provenance["config"]) if provenance.get("config") else {}
    lines = [f"- **source**: {_tally(source_kind(e) for e in episodes)}"]
    if any("source_dataset" in e for e in episodes):
        lines.append(f"- **aggregated from**: {_tally(e.get('source_dataset', '?') for e in episodes)}")
    lines += _made_by(episodes)
    sim = [e for e in episodes if source_kind(e) == "simulation"]
    if sim:
        lines += _simulation(sim, (config or {}).get("sim") or {})
    bags = [e for e in episodes if source_kind(e) == "mcap"]
    if bags:
        lines += _mcap(bags, config or {})
    return "\n".join(lines)


def _made_by(episodes: list[dict]) -> list[str]:
    lines = []
    if any("cube_size_mm" in e for e in episodes):
        lines.append(f"- **cube size (mm)**: {_tally(e.get('cube_size_mm') for e in episodes)}")
    if any("actor" in e for e in episodes):
        who = (f"actor `{e.get('actor')}`, labeler `{e.get('labeler')}`, beta {e.get('beta')}" for e in episodes)
        lines.append(f"- **actor / labeler** (DAgger: beta = P(labeler's action executed)): {_tally(who)}")
    speeds = [e["command_speed"] for e in episodes if "command_speed" in e]
    if speeds:
        lines.append(f"- **command speed omega\\* (rad/s)**: {_span(speeds)}")
    return lines


def _simulation(episodes: list[dict], sim_cfg: dict) -> list[str]:
    lines = []
    ranges = sim_cfg.get("randomization") or {}
    drawn = _drawn(e.get("randomization") or {} for e in episodes)
    if ranges or drawn:
        enabled = ranges.get("enabled", True)
        lines.append(f"- **domain randomization** ({'on' if enabled else 'off'}), configured range / drawn:")
        for name in sorted(set(drawn) | {k for k in ranges if k != "enabled"}):
            conf = ranges.get(name)
            conf = f"[{conf[0]}, {conf[1]}]" if isinstance(conf, list | tuple) and len(conf) == 2 else "-"
            lines.append(f"  - `{name}`: {conf} / {drawn.get(name, '-')}")
    sensor = episodes[0].get("joint_sensor") or sim_cfg.get("joint_sensor")
    if sensor:
        lines.append(f"- **joint sensors**: {_params(sensor)}")
    biases = [v for e in episodes for v in (e.get("joint_sensor_bias") or [])]
    if biases:
        lines.append(f"  - drawn bias (rad): {_span(biases)}")
    if sim_cfg.get("motor_encoder"):
        lines.append(f"- **motor encoders**: {_params(sim_cfg['motor_encoder'])}")
    motor = _drawn(e.get("motor_encoder") or {} for e in episodes)
    if motor:
        lines.append("  - drawn per joint: " + "; ".join(f"`{k}` {v}" for k, v in sorted(motor.items())))
    task = sim_cfg.get("task") or {}
    if task:
        keep = ("episode_seconds", "ema_alpha", "lock_wrist", "drop_below", "drop_radius")
        lines.append(f"- **task**: {_params({k: task[k] for k in keep if k in task})}")
    return lines


def _mcap(episodes: list[dict], cfg: dict) -> list[str]:
    bags = sorted({e.get("source") for e in episodes})
    shown = ", ".join(f"`{b}`" for b in bags[:8]) + (f" and {len(bags) - 8} more" if len(bags) > 8 else "")
    lines = [f"- **ROS 2 bags** ({len(bags)}): {shown}"]
    topics = episodes[0].get("topics")
    if topics:
        lines.append(f"- **topics**: {_params(topics)}")
    if cfg:
        keep = ("time_source", "max_gap_s", "speed", "target", "episode_seconds")
        lines.append(f"- **ingest**: {_params({k: cfg[k] for k in keep if k in cfg})}")
    return lines


def command_section(provenance: dict) -> str:
    command = provenance.get("command")
    text = f"```bash\n{command}\n```" if command else "Not recorded (made from Python, not the command line)."
    if provenance.get("sources"):
        text += "\n\nSources, in order:\n" + "\n".join(f"- `{s}`" for s in provenance["sources"])
    if provenance.get("config"):
        text += f"\n\nConfig (`--config` reads it back):\n\n```yaml\n{provenance['config'].rstrip()}\n```"
    return text


def _drawn(rows) -> dict[str, str]:
    """Per parameter, the span of the values drawn over all episodes (and elements)."""
    values: dict[str, list[float]] = {}
    for row in rows:
        for k, v in row.items():
            flat = np.ravel(np.asarray(v, dtype=float)) if _numeric(v) else None
            if flat is not None:
                values.setdefault(k, []).extend(flat.tolist())
    return {k: _span(v) for k, v in values.items()}


def _numeric(v) -> bool:
    try:
        np.asarray(v, dtype=float)
    except (TypeError, ValueError):
        return False
    return True


def _span(values) -> str:
    a = np.asarray(list(values), dtype=float)
    return f"{a.min():.4g} to {a.max():.4g}" if a.size else "-"


def _tally(values) -> str:
    return ", ".join(f"{k} ({n})" for k, n in Counter(map(str, values)).most_common())


def _params(d: dict) -> str:
    return ", ".join(f"{k} = {v}" for k, v in d.items())


def _table(header: list[str], rows: list[tuple]) -> str:
    cell = lambda v: str(v).replace("|", "\\|")  # noqa: E731
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(cell(v) for v in row) + " |" for row in rows]
    return "\n".join(lines)
