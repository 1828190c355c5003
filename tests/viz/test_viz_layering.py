"""Where vsmlab.viz sits: it may import the model, the analysis and the file writers, never the command line,
the report or the sweeps; the numbers and files behind its pictures import no Matplotlib."""

import ast
from pathlib import Path

import pytest

import vsmlab

SRC = Path(vsmlab.__file__).resolve().parent
VIZ_MODULES = sorted((SRC / "viz").glob("*.py"))


def _imports(path):
    """``(level, module)`` of every import statement in a file, at any depth (lazy imports too)."""
    out = []
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            out += [(0, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            out.append((node.level, node.module or ""))
    return out


def _vsmlab_subpackage(level, module):
    """The vsmlab subpackage an import in ``vsmlab/<pkg>/<mod>.py`` refers to, or None."""
    if level == 0:
        parts = module.split(".")
        return parts[1] if parts[0] == "vsmlab" and len(parts) > 1 else None
    if level == 2:  # from ..pkg import x
        return module.split(".")[0] or None
    return None


@pytest.mark.parametrize("path", VIZ_MODULES, ids=lambda p: p.name)
def test_viz_does_not_import_cli_report_or_sweeps(path):
    used = {_vsmlab_subpackage(level, module) for level, module in _imports(path)}
    assert not used & {"cli", "report", "sweeps"}, f"{path.name} imports {sorted(used & {'cli', 'report', 'sweeps'})}"


@pytest.mark.parametrize("path", [SRC / "analysis" / "_maps.py", SRC / "io" / "_map_data.py"],
                         ids=lambda p: f"{p.parent.name}/{p.name}")
def test_map_numbers_and_files_import_no_matplotlib(path):
    assert not [m for _, m in _imports(path) if m.split(".")[0] == "matplotlib"]

