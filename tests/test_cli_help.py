"""Every command's --help says what it does, shows how it is used, and names its arguments."""

import argparse
import shlex

import pytest

from gesturefsm.cli import build_parser


def _commands() -> dict[str, argparse.ArgumentParser]:
    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    return dict(sub.choices)


COMMANDS = _commands()


def _examples(parser: argparse.ArgumentParser) -> list[str]:
    head, _, body = (parser.epilog or "").partition("\n")
    assert head == "examples:", f"{parser.prog}: no examples in --help"
    return [line.strip() for line in body.splitlines() if line.strip()]


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_every_command_has_a_description_and_examples_in_its_help(name, capsys):
    parser = COMMANDS[name]
    assert parser.description and len(parser.description) > 40, f"{name}: no description"
    examples = _examples(parser)
    assert examples and any(e.startswith(f"gesturefsm {name} ") or e == f"gesturefsm {name}" for e in examples)
    with pytest.raises(SystemExit) as e:
        parser.parse_args(["--help"])
    shown = capsys.readouterr().out
    assert e.value.code == 0
    assert parser.description.split()[0] in shown and "examples:\n  gesturefsm " in shown


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_every_positional_argument_says_what_it_is(name):
    for action in COMMANDS[name]._actions:
        if not action.option_strings:
            assert action.help, f"gesturefsm {name}: positional {action.dest!r} has no help text"


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_every_example_in_the_help_is_a_valid_command_line(name):
    """Parsed, not run: the flags and values each example shows are the ones the command takes."""
    for example in _examples(COMMANDS[name]):
        words = shlex.split(example.split(" | ")[0])
        assert words[0] == "gesturefsm"
        args = build_parser().parse_args(words[1:])  # a bad flag exits 2 here
        assert args.command == words[1]
