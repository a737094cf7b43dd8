"""Every PT variant of the paper's tables (I-III), defined once: ``configs/pt/<name>.yaml``.

Each file is a whole ``train-pt`` / ``lerobot-train`` config (``--config_path``) at the paper's
budget; its ``policy`` block says which variant it is (sensor source, window, encoder,
reconstruction).  Everything else reads the variants from these files: the report's names
(``eval.tables.POLICY_SPECS``), the flags that make a variant (``variant_flags``), the card's title
and report row (``student.ship``) and ``scripts/train_students.py``, which trains each file at the
CPU budget of ``configs/pt/budgets/cpu.yaml`` (values given as flags on top of the file).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[2]
CONFIG_DIR = REPO / "configs" / "pt"
CPU_BUDGET = CONFIG_DIR / "budgets" / "cpu.yaml"
VARIANT_KEYS = ("sensor_source", "n_obs_steps", "encoder", "reconstruction")
SENSOR_TITLES = {"joint": "PT-Joint", "motor": "PT-Motor"}
ENCODER_TITLES = {"transformer": "Transformer", "mlp": "MLP", "lstm": "LSTM"}
SHIPPED = ("pt_joint", "pt_motor")  # the variants whose seed-0 weights ship in policies/


class VariantConfigError(ValueError):
    """A variant or budget file that does not say what it must; the message names file and field."""


def _load_yaml(path: Path) -> dict[str, Any]:
    import yaml

    if not path.is_file():
        raise VariantConfigError(f"{path}: file not found")
    data = yaml.safe_load(path.read_text()) or {}
    if not isinstance(data, dict):
        raise VariantConfigError(f"{path}: not a YAML mapping")
    return data


def variant_files(config_dir: str | Path = CONFIG_DIR) -> dict[str, Path]:
    """{name: file} for every ``<config_dir>/<name>.yaml`` (the budgets sub-folder is not a variant)."""
    files = {p.stem: p for p in sorted(Path(config_dir).glob("*.yaml"))}
    if not files:
        raise VariantConfigError(f"{config_dir}: no PT variant files (*.yaml)")
    return files


def read_variant(path: str | Path) -> dict[str, Any]:
    """The variant a file defines: its ``policy`` block's sensor source, window, encoder, reconstruction."""
    path = Path(path)
    policy = _load_yaml(path).get("policy")
    if not isinstance(policy, dict):
        raise VariantConfigError(f"{path}: no 'policy' block")
    if policy.get("type") != "pt":
        raise VariantConfigError(f"{path}: policy.type is {policy.get('type')!r}, expected 'pt'")
    missing = [k for k in VARIANT_KEYS if k not in policy]
    if missing:
        raise VariantConfigError(f"{path}: policy.{missing[0]} is not set (every variant file names {VARIANT_KEYS})")
    return {k: policy[k] for k in VARIANT_KEYS}


def dataset_of(path: str | Path) -> tuple[str | None, str | None]:
    """(repo_id, root) of a variant file's ``dataset`` block."""
    ds = _load_yaml(Path(path)).get("dataset") or {}
    return ds.get("repo_id"), ds.get("root")


def _flag(v: Any) -> str:
    if isinstance(v, bool):
        return str(v).lower()
    if isinstance(v, float):
        return f"{v:g}"
    return str(v)


def variant_flags(path: str | Path) -> list[str]:
    """The ``train-pt`` policy flags of a variant (on any base config): what ``--config_path`` sets."""
    v = read_variant(path)
    return ["--policy.type=pt", *(f"--policy.{k}={_flag(v[k])}" for k in VARIANT_KEYS)]


def flatten(block: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """A nested YAML block as draccus' dotted keys: {"policy": {"use_amp": True}} -> {"policy.use_amp": True}."""
    out: dict[str, Any] = {}
    for k, v in block.items():
        key = f"{prefix}{k}"
        out.update(flatten(v, key + ".") if isinstance(v, dict) else {key: v})
    return out


def read_budget(path: str | Path = CPU_BUDGET) -> dict[str, Any]:
    """A training budget file as dotted keys; it may not say which variant or dataset (the variant file does)."""
    path = Path(path)
    flat = flatten(_load_yaml(path))
    for key in flat:
        if key.startswith("dataset.") or key in {f"policy.{k}" for k in (*VARIANT_KEYS, "type")}:
            raise VariantConfigError(f"{path}: {key} belongs in a variant file (configs/pt/<name>.yaml), not a budget")
    for key in ("steps", "batch_size"):
        if key not in flat:
            raise VariantConfigError(f"{path}: {key} is not set")
    return flat


def budget_flags(budget: dict[str, Any]) -> list[str]:
    return [f"--{k}={_flag(v)}" for k, v in budget.items()]


def variant_title(policy_cfg: dict) -> str:
    """``PT-Joint``, ``PT-Motor``, or e.g. ``PT-Motor (T = 3, LSTM encoder, no reconstruction)``."""
    base = SENSOR_TITLES.get(policy_cfg.get("sensor_source"), f"PT ({policy_cfg.get('sensor_source')})")
    extra = []
    if policy_cfg.get("n_obs_steps", 10) != 10:
        extra.append(f"T = {policy_cfg['n_obs_steps']}")
    if policy_cfg.get("encoder", "transformer") != "transformer":
        extra.append(f"{ENCODER_TITLES.get(policy_cfg['encoder'], policy_cfg['encoder'])} encoder")
    if not policy_cfg.get("reconstruction", True):
        extra.append("no reconstruction")
    return base + (f" ({', '.join(extra)})" if extra else "")


def variant_name(policy_cfg: dict, config_dir: str | Path = CONFIG_DIR) -> str | None:
    """The name of the variant file that defines this policy config (a trained folder's config.json)."""
    for name, path in variant_files(config_dir).items():
        if all(read_variant(path)[k] == policy_cfg.get(k) for k in VARIANT_KEYS):
            return name
    return None
