"""Start-up: ``vsmlab --help`` and ``--version`` import no numerical library; ``import vsmlab`` is lazy.

Each check runs a fresh interpreter (the test process has long imported NumPy) and looks at ``sys.modules``:
a test that fails when an import creeps back, not a timing assertion.
"""

import subprocess
import sys

import pytest

#: Imported by the library when it computes or draws; none is needed to parse a command line.
HEAVY = ("numpy", "scipy", "matplotlib", "dask", "distributed", "jinja2", "tqdm", "importlib.metadata")


def _heavy_after(code: str) -> list:
    probe = f"{code}\nimport sys\nprint(sorted(m for m in {HEAVY!r} if m in sys.modules))"
    proc = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    return eval(proc.stdout.strip().splitlines()[-1])


def test_building_the_parser_imports_no_numpy():
    assert _heavy_after("import vsmlab.cli\nvsmlab.cli.build_parser()") == []


@pytest.mark.parametrize("argv", [["--help"], ["--version"], ["map", "--help"], ["sweep", "--help"]])
def test_help_and_version_import_no_numpy(argv):
    code = ("import contextlib, io\nfrom vsmlab.cli import main\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n"
            "    try:\n"
            f"        main({argv!r})\n"
            "    except SystemExit:\n"
            "        pass")
    heavy = _heavy_after(code)
    # --version reads the installed version from the package metadata, and only --version does
    assert heavy == (["importlib.metadata"] if argv == ["--version"] else [])


def test_import_vsmlab_is_lazy():
    assert _heavy_after("import vsmlab") == []
    assert "numpy" in _heavy_after("from vsmlab import design\nassert design('3R^RR').n_legs == 3")


def test_the_lazy_package_keeps_its_public_names():
    import vsmlab
    import vsmlab.analysis
    import vsmlab.model
    assert set(vsmlab.__all__) <= set(dir(vsmlab))
    for name in vsmlab.__all__:
        assert getattr(vsmlab, name) is not None
    assert vsmlab.design is vsmlab.model.design and vsmlab.workspace is vsmlab.analysis.workspace
    assert vsmlab.__version__.count(".") >= 2
    assert vsmlab.analysis.MAP_QUANTITIES == ("lndet-min", "lndet-max", "sv", "condition")
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        vsmlab.nope  # noqa: B018


def test_version_is_printed():
    proc = subprocess.run([sys.executable, "-m", "vsmlab.cli", "--version"], capture_output=True, text=True,
                          timeout=60)
    import vsmlab
    assert proc.returncode == 0 and proc.stdout == f"vsmlab {vsmlab.__version__}\n" and proc.stderr == ""


def _imported_after(code: str, module: str) -> bool:
    probe = f"{code}\nimport sys\nprint({module!r} in sys.modules)"
    proc = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    return proc.stdout.strip().splitlines()[-1] == "True"


def test_the_analysis_facade_and_the_cost_model_import_no_numba():
    """Numba (the certified search's kernels, about a second to load) only where a kernel runs (issue 23)."""
    code = ("import vsmlab, vsmlab.analysis\n"
            "from vsmlab.analysis import workspace, StiffnessRange, exact_path_applies, QUANTITY_BINDINGS\n"
            "from vsmlab.analysis.certified import estimate_seconds, POINT_CLASSES\n"
            "cost = estimate_seconds([(vsmlab.design('4R^RR'), 16)], 41, None, False)\n"
            "assert cost.poses == 0 and cost.exact_poses > 0")
    assert not _imported_after(code, "numba")
    # and the names that need it still work, importing it on first use
    assert _imported_after("import vsmlab.analysis\nvsmlab.analysis.directional_range", "numba")
