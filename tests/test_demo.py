"""The main job's code path (make demo) at tiny scale."""

import importlib.util
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def load_demo():
    spec = importlib.util.spec_from_file_location("demo", ROOT / "scripts" / "demo.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules["demo"] = mod  # dataclasses resolve annotations through sys.modules
    spec.loader.exec_module(mod)
    return mod


def test_demo_collects_trains_evaluates_and_reports(random_teacher, tmp_path, capsys):
    demo = load_demo()
    cfg = demo.tiny(
        demo.DemoConfig(
            out=tmp_path / "demo", teacher=Path(random_teacher), baseline=tmp_path / "none", pt_init=tmp_path / "none"
        )
    )
    report = demo.run(cfg)
    text = report.read_text()
    assert "| PT-Joint (this demo) |" in text and "| Teacher (privileged) |" in text
    assert "| Proprio-PPO | not shipped |" in text and "from scratch" in text
    assert (tmp_path / "demo" / "demo.png").stat().st_size > 1000
    from orca_lerobot.eval.filmstrip import gl_available

    if gl_available()[0]:  # the cube turning beside the table, both worlds
        for world in ("sim", "proxy"):
            assert (tmp_path / "demo" / f"filmstrip_{world}.png").stat().st_size > 1000
            assert f"](filmstrip_{world}.png)" in text and f"(filmstrip_{world}.gif)" in text
    else:
        assert "No picture: no OpenGL backend" in text
    out = capsys.readouterr().out
    assert "dataset: " in out and "report:  " in out and "lerobot-train --policy.type=pt" in out
