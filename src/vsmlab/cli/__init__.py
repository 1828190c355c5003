"""The ``vsmlab`` command line: argument parsing and output formats; it calls the public API only.

Nothing in the library imports this subpackage.
"""

from ._main import build_parser, main

__all__ = ["main", "build_parser"]
