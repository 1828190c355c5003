"""The ``vsmlab`` command line: argument parsing and output formats, no maths.

Every error is one line on stderr, ``vsmlab: error: ...``, with exit status 2 for bad input and 1 for a
computation that failed; ``--debug`` shows the traceback instead.  Output files are written atomically
(a temporary file in the same folder, then a rename), so a failed run leaves no half-written file.
"""

from __future__ import annotations

import argparse
import sys
from importlib import import_module

from ..errors import VsmlabError
from ._options import Parser

__all__ = ["main", "build_parser"]


class _VersionAction(argparse.Action):
    """``--version``: looks the version up (importlib.metadata) only when asked, not for every parser built."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS,
                 help="show the version and exit"):
        super().__init__(option_strings=option_strings, dest=dest, default=default, nargs=0, help=help)

    def __call__(self, parser, namespace, values, option_string=None):
        from .. import __version__
        sys.stdout.write(f"vsmlab {__version__}\n")
        parser.exit()


# --------------------------------------------------------------------------------------------------
# parser and entry point
# --------------------------------------------------------------------------------------------------
def build_parser() -> argparse.ArgumentParser:
    """The ``vsmlab`` argument parser with every sub-command.

    It imports only names (:mod:`vsmlab._constants`), not the numerical library: ``vsmlab --help`` and
    ``vsmlab --version`` start without NumPy.  Each command imports what it needs when it runs.

    Returns
    -------
    argparse.ArgumentParser
    """
    return _parser(COMMAND_MODULES)


#: Every sub-command's module, in the order of ``vsmlab --help``: each has a ``register(sub)`` that adds its
#: sub-commands (a test checks that these are the commands each registers).
COMMAND_MODULES = {"_tables": ("designs", "table", "point"), "_pictures": ("map", "draw"),
                   "_reproduce": ("reproduce",), "_sweep": ("sweep",), "_explore": ("explore",),
                   "_control": ("reach", "preload"), "_spring": ("spring",), "_synthesize": ("synthesize",)}


def _parser(modules) -> argparse.ArgumentParser:
    """The ``vsmlab`` parser with the sub-commands of ``modules`` (names of :data:`COMMAND_MODULES`)."""
    parser = Parser(prog="vsmlab", description="Stiffness analysis and design of planar variable stiffness "
                     "mechanisms (Stoeffler, Kumar, Mueller: A Comparative Study on 2-DOF VSMs).")
    parser.add_argument("--version", action=_VersionAction)
    parser.add_argument("--debug", action="store_true", help="show the traceback of an error")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    for name in modules:
        import_module(f"{__package__}.{name}").register(sub)
    return parser


def _parser_for(argv) -> argparse.ArgumentParser:
    """The parser that ``argv`` (without ``--debug``) needs: for a line that starts with a sub-command, only
    its module's sub-commands (a command runs without building, or importing, the parsers of the others, and
    parses the same); otherwise every one (``--help``, ``--version``, an unknown command, none)."""
    command = argv[0] if argv else None
    for name, commands in COMMAND_MODULES.items():
        if command in commands:
            return _parser([name])
    return build_parser()


def main(argv=None) -> int:
    """Run the command line.

    Parameters
    ----------
    argv : list of str, optional
        The arguments after ``vsmlab`` (default ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit status: 0, 2 for bad input, 1 for a computation that failed (:class:`~vsmlab.errors.VsmlabError`
        subclasses say which), 130 when interrupted.
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = _parser_for([a for a in argv if a != "--debug"])
    # --debug is accepted anywhere on the line, also after the sub-command
    debug = "--debug" in argv
    args = parser.parse_args([a for a in argv if a != "--debug"])
    args.debug = debug
    if not getattr(args, "func", None):
        parser.print_help()
        return 0
    try:
        return int(args.func(args) or 0)
    except VsmlabError as exc:
        if args.debug:
            raise
        print(f"vsmlab: error: {exc}", file=sys.stderr)
        return exc.exit_status
    except KeyboardInterrupt:
        print("vsmlab: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0
    except Exception as exc:  # a bug: still one line, with a hint
        if args.debug:
            raise
        msg = str(exc).splitlines()[0] if str(exc) else ""
        print(f"vsmlab: internal error: {type(exc).__name__}: {msg} (run with --debug for the traceback)",
              file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
