"""The package's layering (orca_lerobot/devtools/imports.py): no upward arrow, no circle."""

from orca_lerobot.devtools import imports


def test_no_upward_imports_and_no_circles():
    assert imports.problems() == []


def test_the_check_sees_an_upward_arrow(tmp_path, monkeypatch):
    bad = imports.ROOT / "sim" / "_layering_probe.py"
    bad.write_text("from orca_lerobot.eval import cell  # noqa: F401\n")
    try:
        assert any("upward: sim" in p for p in imports.problems())
    finally:
        bad.unlink()
