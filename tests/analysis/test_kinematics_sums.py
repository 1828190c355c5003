"""The kinematics' written-out sums give what NumPy's reductions gave, bit for bit.

``_kinematics._gram_2`` (the entries of ``A^T A`` of the condition index) adds the rows of ``A`` from the first
to the last, as ``np.sum`` over a short last axis does for fewer than 8 rows; ``LegSolutions.select`` stacks
each leg's elbow instead of a fancy index.  Both must reproduce the previous values exactly, for every batch
shape the callers use (one pose, a batch, a grid of batches) and for non-finite rows.
"""

import numpy as np
import pytest

import vsmlab
from vsmlab.analysis import _kinematics
from vsmlab.analysis._kinematics import condition_index, solve_legs


def _reference(A):
    return (np.sum(A[..., 0] ** 2, axis=-1), np.sum(A[..., 0] * A[..., 1], axis=-1),
            np.sum(A[..., 1] ** 2, axis=-1))


@pytest.mark.parametrize("p", [2, 3, 4, 5, 6, 8, 9])
@pytest.mark.parametrize("batch", [(), (1,), (7,), (20_000,), (3, 5), (2, 1, 4)])
def test_gram_sums_are_numpys(p, batch):
    rng = np.random.default_rng(p * 100 + len(batch))
    A = rng.standard_normal(batch + (p, 2)) * 10.0 ** rng.uniform(-4, 4, batch + (p, 2))
    if A.size > 2 * p:
        A.reshape(-1, p, 2)[0, 0, 0] = np.inf
        A.reshape(-1, p, 2)[1, -1, 1] = np.nan
    got, want = _kinematics._gram_2(A), _reference(A)
    for g, w in zip(got, want):
        assert np.shape(g) == np.shape(w) and np.asarray(g).tobytes() == np.asarray(w).tobytes()


def test_the_check_has_teeth():
    """A sum in another order (last row first) differs somewhere on such data: the comparison can fail."""
    rng = np.random.default_rng(1)
    A = rng.standard_normal((5000, 4, 2)) * 10.0 ** rng.uniform(-4, 4, (5000, 4, 2))
    reversed_sum = np.sum(A[:, ::-1, 0] ** 2, axis=-1)
    assert not np.array_equal(reversed_sum, _reference(A)[0])


def test_condition_index_of_a_workspace_unchanged():
    """The condition index of a whole grid against its definition with np.sum."""
    mech = vsmlab.design("4R^RR", r=0.4, l=0.4, e=0.5)
    cfg = vsmlab.configure(mech, np.random.default_rng(2).uniform(-0.6, 0.6, (4000, 2)), (2, 1, 2, 1))
    A = cfg.A
    with np.errstate(invalid="ignore", over="ignore"):
        a, b, d = _reference(A)
        half_tr = 0.5 * (a + d)
        disc = np.sqrt(np.maximum(0.25 * (a - d) ** 2 + b * b, 0.0))
        lmax = half_tr + disc
        c = np.where(lmax > 0, np.maximum(a * d - b * b, 0.0) / (lmax * lmax), 0.0)
    c = np.where(np.isfinite(c), np.clip(c, 0.0, 1.0), 0.0)
    assert condition_index(A).tobytes() == c.tobytes()


@pytest.mark.parametrize("name", ["2R^R^R", "4R^RR", "3R^RR"])
def test_select_is_the_fancy_index(name):
    mech = vsmlab.design(name)
    legs = solve_legs(mech, np.random.default_rng(3).uniform(-0.5, 0.5, (500, 2)))
    for sol in mech.solutions():
        pick = np.asarray(sol) - 1
        idx = np.arange(pick.size)
        want = (legs.theta[pick, :, idx].T, legs.phi[pick, :, idx].T,
                np.moveaxis(legs.jacobian[pick, :, idx], 0, 1), np.moveaxis(legs.inverse[pick, :, idx], 0, 1))
        for g, w in zip(legs.select(sol), want):
            assert g.shape == w.shape and np.array_equal(g, w, equal_nan=True)
            assert g.flags.c_contiguous
