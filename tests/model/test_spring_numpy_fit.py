"""The spring fit's NumPy B-splines and bounded least squares against SciPy's (BSpline, lsq_linear's BVLS), which
stay the reference here: the same coefficients and laws to round-off."""

from pathlib import Path

import numpy as np
import pytest

from vsmlab.io import read_spring_csv
from vsmlab.model import fit_spring
from vsmlab.model import _spring_fit as sf

interpolate = pytest.importorskip("scipy.interpolate")
optimize = pytest.importorskip("scipy.optimize")

NOISY = Path(__file__).resolve().parents[2] / "examples" / "noisy_spring.csv"


def _scipy_design(knots, n, gamma):
    out = np.empty((gamma.size, n))
    eye = np.eye(n)
    for j in range(n):
        b = interpolate.BSpline(knots, eye[j], sf._DEGREE, extrapolate=False).antiderivative()
        out[:, j] = b(gamma) - b(0.0)
    return out


def _scipy_solve(g, t, pieces, gmax, stiffening, cmin):
    """The fit as it was computed with SciPy (the reference)."""
    knots, n = sf._basis(pieces, gmax)
    X = _scipy_design(knots, n, g)
    if stiffening:
        L = np.tril(np.ones((n, n)))
        lower = np.concatenate([[cmin], np.zeros(n - 1)])
        c = L @ optimize.lsq_linear(X @ L, t, bounds=(lower, np.inf), method="bvls").x
    else:
        c = np.maximum(optimize.lsq_linear(X, t, bounds=(np.full(n, cmin), np.inf), method="bvls").x, cmin)
    r = t - X @ c
    return c, knots, float(r @ r)


def _cases():
    g, t = read_spring_csv(NOISY, measurements=True)
    yield "noisy", np.abs(g), np.sign(g) * t
    for seed in range(6):
        rng = np.random.default_rng(seed)
        x = np.sort(rng.uniform(0.02, 2.0, 40))
        y = 3 * np.sin(x) + 0.4 * x ** 3 + rng.normal(0.0, 0.3 if seed % 2 else 0.05, x.size)
        yield f"seed{seed}", x, y


@pytest.mark.parametrize("name, g, t", list(_cases()), ids=lambda v: v if isinstance(v, str) else "")
@pytest.mark.parametrize("stiffening", [False, True])
def test_design_and_coefficients_equal_scipys_to_round_off(name, g, t, stiffening):
    gmax = float(np.max(g))
    cmin = sf._MIN_STIFFNESS * float(np.max(t)) / gmax
    for pieces in range(1, 15):
        knots, n = sf._basis(pieces, gmax)
        X_ref = _scipy_design(knots, n, g)
        X = sf._torque_design(knots, n, g)
        np.testing.assert_allclose(X, X_ref, rtol=0, atol=1e-14 * np.max(np.abs(X_ref)))
        c_ref, _, rss_ref = _scipy_solve(g, t, pieces, gmax, stiffening, cmin)
        c, _, rss = sf._solve(g, t, pieces, gmax, stiffening, cmin)
        # the same minimiser: its residual to round-off of the residual, its coefficients to the problem's
        # conditioning times round-off
        assert abs(rss - rss_ref) <= 1e-10 * rss_ref
        cond = np.linalg.cond(X)
        np.testing.assert_allclose(c, c_ref, rtol=0, atol=max(1e-12, 1e-15 * cond) * np.max(np.abs(c_ref)))


@pytest.mark.parametrize("stiffening", [False, True])
def test_the_fitted_law_equals_the_scipy_fits(stiffening):
    g, t = read_spring_csv(NOISY, measurements=True)
    fit = fit_spring(g, t, stiffening=stiffening)
    fg, ft = np.abs(g), np.sign(g) * t
    gmax = float(np.max(fg))
    cmin = sf._MIN_STIFFNESS * float(np.max(ft)) / gmax
    c, knots, _ = _scipy_solve(fg, ft, fit.pieces, gmax, stiffening, cmin)
    k = interpolate.BSpline(knots, c, sf._DEGREE)
    s = k.antiderivative()
    x = np.asarray(fit.law.gamma_data)
    scale = float(np.max(ft))
    np.testing.assert_allclose(fit.law.torque_data, s(x) - s(0.0), rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(fit.law.stiffness_data, k(x), rtol=0, atol=1e-12 * scale / gmax)


def test_nnls_solves_known_problems():
    rng = np.random.default_rng(3)
    for _ in range(50):
        A = rng.normal(size=(20, 6))
        b = rng.normal(size=20)
        x = sf._nnls(A, b)
        ref = optimize.nnls(A, b)[0]
        np.testing.assert_allclose(x, ref, rtol=0, atol=1e-10)
        assert np.all(x >= 0)
        # KKT: the gradient vanishes on the free variables and points out on the bound ones
        w = A.T @ (b - A @ x)
        assert np.all(np.abs(w[x > 0]) <= 1e-9) and np.all(w[x == 0] <= 1e-9)
