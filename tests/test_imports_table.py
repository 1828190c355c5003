"""What ``vsmlab table`` imports (issue 23): Table 1 on the exact path needs NumPy and vsmlab's analysis, not the
compiled kernels (Numba), figures (Matplotlib), SciPy, Dask, templates (Jinja2), nor tqdm on a pipe (its bars
are drawn on a terminal only, and importing it costs a short command a tenth of a second), nor the few standard
and NumPy modules only other work needs (``difflib``: a mistyped id; ``numpy.polynomial``: a law's energy by
quadrature).  The process pool (``multiprocessing``, ``concurrent.futures`` with ``logging``, some 25-35 ms) is
imported where a table forks its workers, as Table 1 does on a machine of two cores (its two batches in two
processes, 0.15 s sooner per command than in threads); with one worker it is not.

Each check runs the command in a fresh interpreter (the test process has long imported most of these) and looks
at ``sys.modules`` after it: a test that fails when an import creeps back, not a timing assertion.
"""

import subprocess
import sys

import pytest

#: Modules that a table on the exact path must not import: the certified search's kernels, figures, other
#: sub-commands' libraries and modules (their parsers are built only for them), the progress bars on a pipe,
#: the package metadata (only ``--version`` reads it), the comparison with the paper (``vsmlab reproduce``) and
#: the standard and NumPy modules of the module docstring.
NOT_NEEDED = ("numba", "matplotlib", "scipy", "dask", "distributed", "jinja2", "bokeh", "tqdm", "difflib",
              "numpy.polynomial",
              "importlib.metadata", "vsmlab.analysis._paper", "vsmlab.analysis._maps", "vsmlab.viz",
              "vsmlab.analysis.certified._kernels", "vsmlab.analysis.certified._driver",
              *(f"vsmlab.cli.{m}" for m in ("_pictures", "_reproduce", "_sweep", "_explore", "_control", "_spring",
                                            "_synthesize")))


def _imported_after(code: str, modules) -> tuple:
    """``(stdout, the modules of ``modules`` imported)`` after ``code`` ran in a fresh interpreter."""
    probe = code + f"print(sorted(m for m in {tuple(modules)!r} if m in sys.modules))\n"
    proc = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    *lines, heavy = proc.stdout.strip().splitlines()
    return "\n".join(lines), eval(heavy)


def _imported_by(argv: list, modules=NOT_NEEDED) -> tuple:
    """``(stdout, the modules of ``modules`` (default NOT_NEEDED) imported)`` after ``vsmlab argv`` ran in a
    fresh interpreter, its stderr a pipe."""
    return _imported_after("import contextlib, io, runpy, sys\n"
                           f"sys.argv = ['vsmlab', *{argv!r}]\n"
                           "out = io.StringIO()\n"
                           "with contextlib.redirect_stdout(out):\n"
                           "    try:\n"
                           "        runpy.run_module('vsmlab.cli', run_name='__main__')\n"
                           "    except SystemExit as exc:\n"
                           "        assert exc.code in (0, None), exc.code\n"
                           "sys.stdout.write(out.getvalue())\n", modules)


#: The process pool's modules: a table with one worker computes its cells in this process and imports none.
POOL_MODULES = ("multiprocessing", "concurrent.futures", "logging")


def test_a_table_with_one_worker_imports_no_process_pool():
    _, heavy = _imported_after("import sys\n"
                               "import vsmlab\n"
                               "table = vsmlab.stiffness_table(['3R^RR', '4R^RR'], resolution=21, workers=1)\n"
                               "assert len(table.rows) == 24, len(table.rows)\n", POOL_MODULES)
    assert heavy == []


@pytest.mark.parametrize("fmt", ["text", "json"])
def test_a_table_on_the_exact_path_imports_only_what_it_uses(fmt):
    # 3R^RR has a 1-D preload space (the ends of an interval), 4R^RR a 2-D one (the polygon's edges)
    out, heavy = _imported_by(["table", "--design", "3R^RR", "--design", "4R^RR", "--resolution", "21",
                               "--format", fmt])
    assert heavy == []
    assert "4R^RR" in out  # the table was computed and written


#: The certified search's other modules, and analysis modules a table does not use: the exact path imports
#: none of them either (they build the joint tables, faces and control quantities of the branch and bound).
SEARCH_MODULES = tuple(f"vsmlab.analysis.certified.{m}" for m in (
    "_faces", "_tables", "_forms", "_form_kernels", "_directional", "_spring_space", "_problem")) + tuple(
    f"vsmlab.analysis.{m}" for m in ("_control", "_quantities", "_orientation"))


@pytest.mark.parametrize("geometry", ["0.5,0.25,0.5", "0.4,0.4,0.5"])
def test_table_1_as_a_command_imports_only_what_it_uses(geometry):
    """The paper's Table 1, each geometry as one command (the issue's goal): no kernels, no search modules."""
    probe_list = NOT_NEEDED + SEARCH_MODULES
    out, heavy = _imported_by(["table", "--geometry", geometry, "--resolution", "41", "--format", "csv"],
                              probe_list)
    assert heavy == []
    assert out.count("4R^RR") == 16  # one csv row per cell of the 16 solutions


def test_a_loaded_table_still_imports_the_kernels():
    """The certified path (a load) does need the compiled kernels: the check above is not vacuous."""
    _, heavy = _imported_by(["table", "--design", "3R^RR", "--resolution", "5", "--load", "1,0"],
                            NOT_NEEDED + SEARCH_MODULES)
    assert "numba" in heavy and "vsmlab.analysis.certified._tables" in heavy


def test_a_mistyped_design_still_gets_its_suggestion():
    """difflib, imported only for a suggestion, is there when one is made."""
    probe = ("import sys\n"
             "from vsmlab.errors import UnknownDesignError\n"
             "from vsmlab.model import design\n"
             "assert 'difflib' not in sys.modules\n"
             "try:\n"
             "    design('4RRR')\n"
             "except UnknownDesignError as exc:\n"
             "    print(exc)\n")
    proc = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert "did you mean 4R^RR?" in proc.stdout
