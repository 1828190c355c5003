"""Fixtures of the synthesis tests: small task files (coarse grids, few evaluations) written to a folder."""

from __future__ import annotations

import os

import pytest

try:
    import optuna  # noqa: F401
except ImportError:
    # under CI the extra must be there (make install installs it): a missing Optuna fails, never skips green
    if os.environ.get("CI"):
        raise
    pytest.skip("the synthesis extra (Optuna) is not installed", allow_module_level=True)

#: Two designs, r and l free, a load and an area constraint, on a coarse grid: a few ms per evaluation.
SMALL_TASK = """
name = "small"
[design]
designs = ["3R^RR", "2R^R^R"]
[design.variables]
r = [0.2, 0.6]
l = [0.2, 0.6]
e = 0.5
[task]
region = "workspace"
resolution = 17
load = [0, -5]
solution = "best"
[[objectives]]
maximise = "wssm"
[[constraints]]
quantity = "area"
min = 0.25
"""

#: One variable, r of 3R^RR, on a fixed disc: wssm is smooth in r with its maximum inside the interval
#: (near r = 0.42), so brute force on a fine grid knows the optimum.
ONE_D_TASK = """
name = "one variable"
[design]
designs = ["3R^RR"]
variables = {r = [0.3, 0.7], l = 0.4}
[task]
region = {disc = [0.0, 0.0, 0.15]}
resolution = 9
solution = "1-1-1"
[[objectives]]
maximise = "wssm"
"""


@pytest.fixture
def write_task(tmp_path):
    """``write_task(text, name="task.toml") -> path``: a task file in the test's folder."""

    def write(text, name="task.toml"):
        path = tmp_path / name
        path.write_text(text)
        return path

    return write
