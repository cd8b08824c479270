"""Library options name themselves in errors; the CLI, which owns the flags, names the flag."""

import pytest

from gesturefsm.cli import main
from gesturefsm.errors import OptionError
from gesturefsm.recognize.dynamic.model import Options


def test_a_bad_library_option_names_the_option_not_a_flag():
    with pytest.raises(OptionError) as e:
        Options(band=2.0)
    assert str(e.value) == "band: must be a number within [0, 1], got 2.0"
    with pytest.raises(OptionError, match="^distance: unknown distance 'dwt'; did you mean 'dtw'"):
        Options(distance="dwt")


def test_the_cli_names_the_flag_of_a_bad_option(capsys):
    assert main(["replay", "--source", "synthetic", "--filter", "kalman"]) == 2
    assert capsys.readouterr().err.strip() == "--filter: unknown filter 'kalman' (known: one-euro)"
