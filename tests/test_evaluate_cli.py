"""``orca-lerobot evaluate``: the README's flags, strict JSON with omega_z, and refusals of what
would score trials that never ran or a policy that does not act."""

import json
import shutil

import numpy as np
import pytest

from orca_lerobot.cli import main


def _strict(text: str):
    def refuse(name):
        raise ValueError(f"bare {name} in JSON")

    return json.loads(text, parse_constant=refuse)


def evaluate(policy, tmp_path, *flags):
    out = tmp_path / "eval.json"
    main(
        [
            "evaluate",
            "--policy",
            str(policy),
            "--trials",
            "2",
            "--seconds",
            "0.5",
            "--json",
            str(out),
            "--no-progress",
            *flags,
        ]
    )
    return _strict(out.read_text())


def test_direction_minus_z_as_the_readme_prints_it(random_teacher, tmp_path, capsys):
    res = evaluate(random_teacher, tmp_path, "--direction", "-z", "--speed", "1.0")
    assert res["speed"] == -1.0
    assert set(res) >= {"rpm", "ra", "dfsr", "dc", "omega_z", "per_trial"}
    assert set(res["omega_z"]) == {"mean", "std"} and len(res["per_trial"]["omega_z"]) == 2
    _strict(capsys.readouterr().out.strip().splitlines()[-1])  # stdout's JSON line is strict too


def test_a_trial_without_rotation_or_drop_has_dfsr_null(random_teacher, tmp_path):
    res = evaluate(random_teacher, tmp_path)  # 0.5 s: no complete rotation, and no drop
    per = res["per_trial"]
    for dfsr, dc in zip(per["dfsr"], per["dc"], strict=True):
        assert dfsr is None or dc > 0 or dfsr < 100
    if all(d is None for d in per["dfsr"]):
        assert res["dfsr"]["mean"] is None


@pytest.mark.parametrize(
    "flag,value",
    [
        ("--seconds", "0"),
        ("--seconds", "-1"),
        ("--seconds", "nan"),
        ("--trials", "0"),
        ("--trials", "-2"),
        ("--speed", "nan"),
        ("--speed", "inf"),
        ("--speed", "0"),
        ("--speed", "-1"),
    ],
)
def test_flags_that_would_score_nothing_are_refused_in_one_line(random_teacher, tmp_path, flag, value):
    with pytest.raises(SystemExit) as exc:
        main(["evaluate", "--policy", str(random_teacher), "--no-progress", flag, value])
    msg = str(exc.value.code)
    assert flag in msg and "\n" not in msg and value in msg


def _copy_with(tiny_pt, tmp_path, change):
    dst = tmp_path / "policy"
    shutil.copytree(tiny_pt, dst)
    change(dst)
    return dst


def test_non_finite_actions_fail_naming_the_policy(tiny_pt, tmp_path):
    from safetensors.numpy import load_file, save_file

    def poison(dst):
        weights = load_file(dst / "model.safetensors")
        weights = {k: np.full_like(v, np.nan) if v.dtype.kind == "f" else v for k, v in weights.items()}
        save_file(weights, dst / "model.safetensors")

    policy = _copy_with(tiny_pt, tmp_path, poison)
    with pytest.raises(SystemExit) as exc:
        main(["evaluate", "--policy", str(policy), "--trials", "2", "--seconds", "0.5", "--no-progress"])
    msg = str(exc.value.code)
    assert str(policy) in msg and "non-finite" in msg and "\n" not in msg


@pytest.mark.parametrize(
    "damage,file",
    [
        (lambda d: (d / "config.json").write_text('{"type": "pt", '), "config.json"),
        (
            lambda d: (d / "model.safetensors").write_bytes((d / "model.safetensors").read_bytes()[:300]),
            "model.safetensors",
        ),
    ],
    ids=["corrupt-config", "truncated-weights"],
)
def test_a_damaged_policy_folder_is_one_line_naming_the_file(tiny_pt, tmp_path, capsys, damage, file, monkeypatch):
    monkeypatch.delenv("ORCA_DEBUG", raising=False)
    policy = _copy_with(tiny_pt, tmp_path, damage)
    with pytest.raises(SystemExit) as exc:
        main(["evaluate", "--policy", str(policy), "--trials", "1", "--seconds", "0.5", "--no-progress"])
    msg = str(exc.value.code)
    assert str(policy / file) in msg and "\n" not in msg
    assert "Traceback" not in capsys.readouterr().err


def test_debug_shows_the_traceback(tiny_pt, tmp_path):
    policy = _copy_with(tiny_pt, tmp_path, lambda d: (d / "config.json").write_text("{"))
    with pytest.raises(Exception) as exc:
        main(["--debug", "evaluate", "--policy", str(policy), "--no-progress"])
    assert not isinstance(exc.value, SystemExit)


def test_a_draccus_config_with_overrides_and_flags_on_top(random_teacher, tmp_path):
    """evaluate takes a config file like every other stage; --protocol.x=... overrides it, and a
    flag (as the README prints them) wins over both."""
    cfg = tmp_path / "eval.yaml"
    cfg.write_text(f"policy: {random_teacher}\nprotocol:\n  cube_size_mm: 60\n  trials: 2\n  seconds: 0.5\n")
    out = tmp_path / "eval.json"
    main(["evaluate", "--config", str(cfg), "--protocol.seed=7", "--trials", "3", "--json", str(out), "--no-progress"])
    r = _strict(out.read_text())
    assert (r["cube_mm"], r["trials"], r["seconds"], r["seed"]) == (60.0, 3, 0.5, 7)
    cfg.write_text(f"policy: {random_teacher}\nprotocol:\n  trails: 2\n")
    with pytest.raises(SystemExit, match=r"eval\.yaml: .*trails"):
        main(["evaluate", "--config", str(cfg)])
