"""Fixtures shared by the whole test suite: the in-process CLI runner, the project's folders, common mechanisms.

The tests mirror the packages: ``tests/model``, ``tests/analysis``, ``tests/io``, ``tests/viz``,
``tests/sweeps``, ``tests/report`` and ``tests/cli``.  Reference data copied into ``tests/data`` says where it
came from in ``tests/data/README.md``.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from vsmlab.cli import main

#: The project's folders; module-level so that ``pytest.mark.parametrize`` can use them at collection time.
ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
DATA = Path(__file__).resolve().parent / "data"


def run_cli_in_process(argv, capsys) -> tuple:
    """Run ``vsmlab`` in-process: ``(exit status, stdout, stderr)``.

    argparse errors exit from inside ``parse_args`` with SystemExit; they count as the exit status.
    """
    try:
        status = main([str(a) for a in argv])
    except SystemExit as exc:
        status = exc.code
    out, err = capsys.readouterr()
    return status, out, err


@pytest.fixture
def run_cli(capsys):
    """``run_cli(*argv) -> (exit status, stdout, stderr)``: the command line, in-process."""

    def run(*argv):
        return run_cli_in_process(argv, capsys)

    return run


@pytest.fixture(scope="session")
def examples_dir() -> Path:
    """The ``examples/`` folder: mechanism files, the paper's spring as CSV, runnable scripts."""
    return EXAMPLES


@pytest.fixture(scope="session")
def data_dir() -> Path:
    """The ``tests/data/`` folder: reference values (see its README for their origin)."""
    return DATA


@pytest.fixture(scope="session")
def paper_design():
    """``paper_design(id, geometry="A")``: a paper design at one of the paper's geometries, cached."""
    from vsmlab.model import PAPER_GEOMETRIES, design

    cache = {}

    def build(design_id: str, geometry: str = "A"):
        key = (design_id, geometry)
        if key not in cache:
            r, l, e = PAPER_GEOMETRIES[geometry]
            cache[key] = design(design_id, r=r, l=l, e=e)
        return cache[key]

    return build
