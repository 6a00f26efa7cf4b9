"""``robo-arena --version`` and ``robo_arena.__version__`` give the installed distribution's version."""

from importlib import metadata

import pytest

import robo_arena
from robo_arena.cli import main


def test_version_is_the_distributions():
    assert robo_arena.__version__ == metadata.version("robo-arena")


def test_cli_prints_the_version(capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["--version"])
    assert exit_info.value.code == 0
    assert capsys.readouterr().out.strip() == f"robo-arena {metadata.version('robo-arena')}"
