"""The ``vsmlab`` command line: argument parsing and output formats, no maths.

Every error is one line on stderr, ``vsmlab: error: ...``, with exit status 2 for bad input and 1 for a
computation that failed; ``--debug`` shows the traceback instead.  Output files are written atomically
(a temporary file in the same folder, then a rename), so a failed run leaves no half-written file.
"""

from __future__ import annotations

import argparse
import sys

from .. import __version__
from ..errors import VsmlabError
from ._options import Parser

__all__ = ["main", "build_parser"]


# --------------------------------------------------------------------------------------------------
# parser and entry point
# --------------------------------------------------------------------------------------------------
def build_parser() -> argparse.ArgumentParser:
    """The ``vsmlab`` argument parser with every sub-command.

    Returns
    -------
    argparse.ArgumentParser
    """
    parser = Parser(prog="vsmlab", description="Stiffness analysis and design of planar variable stiffness "
                     "mechanisms (Stoeffler, Kumar, Mueller: A Comparative Study on 2-DOF VSMs).")
    parser.add_argument("--version", action="version", version=f"vsmlab {__version__}")
    parser.add_argument("--debug", action="store_true", help="show the traceback of an error")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)

    _register_commands(sub)
    return parser


def _register_commands(sub):
    """Every sub-command lives in its own module with a ``register(sub)``."""
    from . import _pictures, _reproduce, _sweep, _tables
    for module in (_tables, _pictures, _reproduce, _sweep):
        module.register(sub)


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
    parser = build_parser()
    argv = list(sys.argv[1:] if argv is None else argv)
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
