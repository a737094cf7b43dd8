"""`orca-lerobot --help` and every subcommand's --help print their usage (argparse formats each
help string with %, so a bare percent sign in one breaks the whole listing)."""

import re

import pytest

from orca_lerobot.cli import main


def _help(argv: list[str], capsys) -> str:
    with pytest.raises(SystemExit) as exit_:
        main(argv)
    assert exit_.value.code == 0
    return capsys.readouterr().out


def test_every_subcommand_prints_its_help(capsys):
    listing = _help(["--help"], capsys)
    commands = re.search(r"\{([a-z0-9,-]+)\}", listing).group(1).split(",")
    assert {"train-teacher", "train-pt", "collect", "evaluate", "distill", "ship-policy"} <= set(commands)
    assert "with 95% intervals" in " ".join(listing.split())
    for command in commands:
        assert f"usage: orca-lerobot {command}" in _help([command, "--help"], capsys)
