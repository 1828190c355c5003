"""Tests of vsmlab.analysis._maps: map_quantity, check_quantity, well_conditioned_pose (no Matplotlib)."""

import subprocess
import sys

import numpy as np
import pytest

from vsmlab.analysis import (MAP_QUANTITIES, QUANTITY_LABELS, check_quantity, configure, map_quantity,
                             well_conditioned_pose, workspace, wssm)
from vsmlab.errors import EmptyWorkspaceError, OptionError
from vsmlab.model import DESIGN_IDS, design

RES = 41


@pytest.fixture(scope="module")
def mapped():
    """3R^RR, geometry B, solution (1, 2, 1): the sv map and the independent wssm result."""
    mech = design("3R^RR", r=0.4, l=0.4, e=0.5)
    sol = (1, 2, 1)
    return mech, sol, wssm(mech, sol, resolution=RES)


@pytest.mark.parametrize("quantity", MAP_QUANTITIES)
def test_map_quantity_matches_library(mapped, quantity):
    mech, sol, ref = mapped
    ws, values, label, rng = map_quantity(mech, sol, quantity, RES)
    expected = {"lndet-min": ref.range.minimum.lndet, "lndet-max": ref.range.maximum.lndet, "sv": ref.sv,
                "condition": ref.workspace.config.condition}[quantity]
    assert values.shape == (ref.points,)
    np.testing.assert_array_equal(ws.points, ref.workspace.points)
    np.testing.assert_allclose(values, expected, rtol=1e-12, atol=1e-12)
    assert label == QUANTITY_LABELS[quantity]
    np.testing.assert_allclose(rng.sv, ref.sv, rtol=1e-12)
    if quantity == "sv":
        assert np.nanmean(values) == pytest.approx(ref.wssm, rel=1e-12)


def test_every_quantity_has_a_label():
    from vsmlab._constants import CONTROL_MAP_QUANTITIES
    assert set(QUANTITY_LABELS) == set(MAP_QUANTITIES + CONTROL_MAP_QUANTITIES)


@pytest.mark.parametrize("given,canonical", [("sv", "sv"), (" SV ", "sv"), ("LnDet-Min", "lndet-min"),
                                             ("condition\n", "condition")])
def test_check_quantity_canonicalises(given, canonical):
    assert check_quantity(given) == canonical


@pytest.mark.parametrize("bad", ["lndet", "SV2", "", "det", None])
def test_check_quantity_rejects_unknown(bad):
    with pytest.raises(OptionError, match="allowed: lndet-min, lndet-max, sv, condition"):
        check_quantity(bad)


@pytest.mark.parametrize("bad", ["lndet", "SV2", "", "det"])
def test_map_quantity_rejects_unknown_quantity(bad):
    with pytest.raises(OptionError, match="allowed: lndet-min, lndet-max, sv, condition"):
        map_quantity(design("2R^2RR"), (1, 1), bad, RES)


def test_map_quantity_empty_workspace():
    # legs far too short to meet: no grid point is reachable
    mech = design("2R^R^R", r=0.05, l=0.05, e=0.5)
    with pytest.raises(EmptyWorkspaceError, match=r"2R\^R\^R solution 1-1 has no workspace point on the 21x21"):
        map_quantity(mech, (1, 1), "sv", 21)


def test_default_pose_is_well_conditioned():
    rng = np.random.default_rng(0)
    for design_id in rng.choice(DESIGN_IDS, size=3, replace=False):
        mech = design(str(design_id))
        x = well_conditioned_pose(mech)
        assert x.shape == (2,)
        ws = workspace(mech, [1] * mech.n_legs, 41)
        cond = configure(mech, x[None], [1] * mech.n_legs).condition[0]
        assert cond >= 0.5 * ws.config.condition.max()
        assert any(np.allclose(x, p) for p in ws.points)  # a grid point of the workspace


def test_default_pose_of_an_empty_workspace():
    mech = design("2R^R^R", r=0.05, l=0.05, e=0.5)
    with pytest.raises(EmptyWorkspaceError, match=r"solution 2-1 has no workspace point on a 41x41 grid"):
        well_conditioned_pose(mech, (2, 1))


def test_analysis_does_not_import_matplotlib():
    code = "import sys, vsmlab.analysis; print('matplotlib' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_map_quantity_on_the_fitted_grid():
    from vsmlab.analysis import stiffness_range, workspace_fitted
    mech = design("3R^RR", r=0.4, l=0.4, e=0.5)
    ws, values, _, rng = map_quantity(mech, (1, 2, 1), "sv", cells=60)
    ref = workspace_fitted(mech, (1, 2, 1), cells=60)
    assert ws.fitted and max(ws.mask.shape) == 61
    np.testing.assert_array_equal(ws.points, ref.points)
    np.testing.assert_allclose(values, stiffness_range(ref.config).sv, rtol=1e-12)
    assert rng.x.shape == ws.points.shape
    # the default stays the paper's grid
    assert not map_quantity(mech, (1, 2, 1), "sv", RES)[0].fitted
