"""The command line builds the parsers of the sub-command it runs only (issue 23: a command should not import
the other commands' modules); it parses every line as the whole parser does."""

from __future__ import annotations

import argparse
from importlib import import_module

import pytest

from vsmlab.cli import _main
from vsmlab.cli._options import Parser


def _choices(parser) -> list:
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return list(sub.choices)


def test_each_module_registers_the_commands_listed_for_it():
    for name, commands in _main.COMMAND_MODULES.items():
        parser = Parser(prog="vsmlab")
        import_module(f"vsmlab.cli.{name}").register(parser.add_subparsers(dest="command", parser_class=Parser))
        assert tuple(_choices(parser)) == commands, name
    # and the whole parser has them all, in that order
    assert _choices(_main.build_parser()) == [c for cs in _main.COMMAND_MODULES.values() for c in cs]


LINES = [["table", "--geometry", "0.4,0.4,0.5", "--format", "json"],
         ["table", "--design", "3R^RR", "--load", "1,0", "--geometric-stiffness"],
         ["point", "4R^RR", "--at", "-0.05,0.02", "--direction", "30"],
         ["designs"],
         ["map", "3R^RR", "--cells", "6", "--output", "m.png"],
         ["reach", "3R^RR", "--at", "0.05,0.02", "--directions", "4", "--output", "r.png"],
         ["sweep", "3R^RR", "--r", "0.4,0.5", "--l", "0.25", "--resolution", "11", "--output", "s.csv"],
         ["spring", "--help-not-an-option-of-spring"]]


@pytest.mark.parametrize("argv", LINES[:-1], ids=lambda a: a[0])
def test_a_command_parses_as_with_every_command(argv):
    assert vars(_main._parser_for(argv).parse_args(argv)) == vars(_main.build_parser().parse_args(argv))
    assert _choices(_main._parser_for(argv)) == list(next(cs for cs in _main.COMMAND_MODULES.values()
                                                          if argv[0] in cs))


@pytest.mark.parametrize("argv", [[], ["--help"], ["--version"], ["--debug", "--help"], ["nope"], ["-h", "table"]])
def test_help_version_and_unknown_commands_get_the_whole_parser(argv):
    assert _choices(_main._parser_for(argv)) == _choices(_main.build_parser())


def test_an_error_in_a_command_is_the_same_line(capsys):
    argv = LINES[-1]
    messages = []
    for parser in (_main._parser_for(argv), _main.build_parser()):
        with pytest.raises(SystemExit) as exc:
            parser.parse_args(argv)
        messages.append((exc.value.code, capsys.readouterr().err))
    assert messages[0] == messages[1] and messages[0][0] == 2 and "vsmlab: error:" in messages[0][1]
