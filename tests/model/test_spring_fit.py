"""fit_spring: a shape-constrained fit of noisy measurements (odd, strictly increasing, optionally stiffening)."""

from __future__ import annotations

import numpy as np
import pytest

from vsmlab.errors import SpringLawError
from vsmlab.model import MeasuredSpring, SpringFit, fit_spring


def _paper(g):
    return 5.0 * np.sin(g) + g ** 3


def _noisy(seed=0, sigma=0.3, m=30, both_sides=False):
    rng = np.random.default_rng(seed)
    g = np.linspace(0.05, np.pi, m)
    if both_sides:
        g = np.concatenate([-g[::2], g[1::2]])
    return g, _paper(g) + rng.normal(0.0, sigma, g.size), sigma


@pytest.mark.parametrize("stiffening", [False, True])
def test_a_noisy_sample_of_a_known_law_is_fitted_within_the_noise(stiffening):
    g, t, sigma = _noisy()
    assert not np.all(np.diff(t) > 0)  # the measurements themselves are not a valid law
    fit = fit_spring(g, t, stiffening=stiffening)
    assert isinstance(fit, SpringFit) and isinstance(fit.law, MeasuredSpring)
    x = np.linspace(0.0, np.pi, 401)
    assert np.max(np.abs(fit.law.torque(x) - _paper(x))) < 3 * sigma
    assert 0.5 * sigma < fit.rms < 1.5 * sigma
    assert fit.max_residual == pytest.approx(np.max(np.abs(t - fit.law.torque(g))))
    np.testing.assert_allclose(fit.residuals, t - fit.law.torque(g))
    assert fit.law.fit == fit.kind == ("stiffening" if stiffening else "monotone")


@pytest.mark.parametrize("seed", range(4))
def test_the_fit_is_odd_and_increasing_and_stiffening_when_asked(seed):
    g, t, _ = _noisy(seed, sigma=1.0)
    x = np.linspace(-np.pi, np.pi, 2001)
    for stiffening in (False, True):
        law = fit_spring(g, t, stiffening=stiffening).law
        np.testing.assert_allclose(law.torque(-x), -law.torque(x), atol=1e-12)
        assert np.all(np.diff(law.torque(x)) > 0) and np.all(law.stiffness(x) > 0)
        if stiffening:
            assert law.is_stiffening
            k = law.stiffness(x[x >= 0])
            assert np.all(np.diff(k) >= -1e-10 * k.max())


def test_a_softening_law_is_not_made_stiffening_without_being_asked():
    g = np.linspace(0.05, 1.5, 40)
    t = np.tanh(2 * g) + np.random.default_rng(1).normal(0, 0.005, g.size)
    assert not fit_spring(g, t).law.is_stiffening
    stiff = fit_spring(g, t, stiffening=True)
    assert stiff.law.is_stiffening and stiff.rms > 5 * fit_spring(g, t).rms  # the constraint costs


def test_two_sided_measurements_are_folded():
    g, t, sigma = _noisy(both_sides=True)
    fit = fit_spring(g, t, stiffening=True)
    x = np.linspace(0.0, np.pi, 101)
    assert np.max(np.abs(fit.law.torque(x) - _paper(x))) < 3 * sigma
    assert fit.residuals.shape == g.shape


def test_pieces_and_gamma_max():
    g, t, _ = _noisy()
    fit = fit_spring(g, t, pieces=5, gamma_max=2.0)
    assert fit.pieces == 5 and fit.law.gamma_max == 2.0
    assert np.isnan(fit.residuals[g > 2.0]).all() and np.isfinite(fit.residuals[g <= 2.0]).all()


def test_the_law_is_exactly_its_values_and_slopes():
    g, t, _ = _noisy()
    law = fit_spring(g, t, stiffening=True).law
    again = MeasuredSpring(law.gamma_data, law.torque_data, stiffness_data=law.stiffness_data)
    x = np.linspace(-np.pi, np.pi, 777)
    np.testing.assert_array_equal(again.torque(x), law.torque(x))
    np.testing.assert_allclose(law.stiffness(np.asarray(law.gamma_data)), law.stiffness_data, rtol=1e-12)


@pytest.mark.parametrize("gamma, torque, match", [
    ([0.1, 0.2], [1.0, 2.0], "at least 3 samples"),
    ([0.1, 0.2, np.nan], [1.0, 2.0, 3.0], "finite"),
    ([0.1, 0.2, 0.3], [-1.0, -2.0, -3.0], "do not rise"),
    ([[0.1, 0.2, 0.3]], [[1.0, 2.0, 3.0]], "1-D"),
    ("abc", [1.0], "sequences of numbers|1-D"),
])
def test_bad_measurements_are_refused(gamma, torque, match):
    with pytest.raises(SpringLawError, match=match):
        fit_spring(gamma, torque)


def test_bad_options_are_refused():
    g, t, _ = _noisy()
    with pytest.raises(SpringLawError, match="pieces"):
        fit_spring(g, t, pieces=0)
    with pytest.raises(SpringLawError, match="gamma_max"):
        fit_spring(g, t, gamma_max=4.0)


def test_non_monotone_samples_point_to_the_fit():
    with pytest.raises(SpringLawError, match="fit_spring"):
        MeasuredSpring([0.0, 0.1, 0.2], [0.0, 0.5, 0.4])


def test_a_fit_in_a_spec():
    from vsmlab.model import spring_from_spec
    g, t, _ = _noisy()
    law = spring_from_spec({"kind": "measured", "gamma": list(g), "torque": list(t), "fit": "stiffening"})
    assert law.is_stiffening and law.fit == "stiffening"
    with pytest.raises(SpringLawError, match="monotone"):
        spring_from_spec({"kind": "measured", "gamma": list(g), "torque": list(t), "fit": "smooth"})
