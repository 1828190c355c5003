"""The joint-stiffness tables of the certified optimiser: slopes against finite differences, enclosures
against exact values, for an SEA's ``kappa`` and a VIA's largest and smallest stiffness."""

from __future__ import annotations

import numpy as np
import pytest

import vsmlab
from vsmlab.model import CallableSpring
from vsmlab.analysis.certified import kappa_table, via_optimum
from vsmlab.analysis.certified._tables import via_tables as build_via_tables

LAWS = {
    "paper": vsmlab.paper_spring,
    "softening": lambda: CallableSpring(lambda g: 5.0 * np.arctan(g), lambda g: 5.0 / (1.0 + g * g),
                                        gamma_max=2.0, name="5 arctan"),
}


@pytest.fixture(scope="module", params=list(LAWS))
def via_tables(request):
    spring = LAWS[request.param]()
    kt = kappa_table(spring)
    gmax, gmin = build_via_tables(spring, 4096, kt)
    return kt, {"max": gmax, "min": gmin}


@pytest.mark.parametrize("sense", ["max", "min"])
def test_a_via_tables_slopes_agree_with_finite_differences_of_its_optimum(via_tables, sense):
    kt, tables = via_tables
    cap = tables[sense].cap
    t = np.linspace(0.013, 0.987, 397) * cap
    h = 1e-5 * cap
    g_plus = via_optimum(kt, t + h, sense, certify=False)[0]
    g_minus = via_optimum(kt, t - h, sense, certify=False)[0]
    fd = (g_plus - g_minus) / (2 * h)
    _, slope = tables[sense].value_and_slope(t)
    # the optimum has kinks where it moves between a bound and the inside of the co-contraction's range;
    # a central difference across one is off, so the check asks for agreement at nearly every torque
    close = np.abs(slope - fd) <= 1e-5 * (1.0 + np.abs(fd))
    assert np.mean(close) >= 0.97, f"slopes differ from finite differences at {np.sum(~close)} of {t.size} torques"
    # and where the optimum's second spring sits at its bound (the first search's case), the slope is right too
    assert np.all(np.sign(slope[close]) == np.sign(fd[close]))


@pytest.mark.parametrize("sense", ["max", "min"])
def test_a_via_tables_enclosures_hold_the_optimum_and_are_tight_almost_everywhere(via_tables, sense):
    kt, tables = via_tables
    table = tables[sense]
    t = np.random.default_rng(1).random(2000) * table.cap
    g = via_optimum(kt, t, sense)[0]  # achievable, and within 1e-12 of the optimum by its own certificate
    glo, ghi, _, _ = table.bounds(t, t)
    rel = 1e-12 * np.abs(g)
    if sense == "max":
        assert np.all(g <= ghi + rel)
    else:
        assert np.all(g >= glo - rel)
    width = np.log(ghi) - np.log(glo)
    # a wide enclosure remains only in the cells of a kink of the optimum (about 1 in 1000 of the torques for
    # the paper's law; a wrong slope on the moving bound of the co-contraction once made it 2 in 3)
    assert np.mean(width > 1e-6) <= 0.01


def test_a_kinked_measured_law_has_its_one_sided_slope_and_convexity_at_zero():
    """A fitted law whose stiffness falls after gamma = 0 (examples/noisy_spring.csv, monotone fit): the table's
    first slope is kappa'(0+) (not the mean of both sides, 0), its slope enclosures over small intervals [0, b]
    hold the law's slopes there, and ln kappa is convex on one sign (log_convex_reach) but not across 0."""
    from .test_certified import kinked_fitted_spring

    law = kinked_fitted_spring()
    table = kappa_table(law)
    gamma = np.array([1e-9, 1e-6, 1e-4])
    right = law.curvature(gamma) / law.stiffness(gamma)  # kappa'(t) = s''(gamma) / s'(gamma) at t = s(gamma)
    assert right[0] < -1e-3  # a concave kink
    assert table.slopes[0] == pytest.approx(right[0], rel=1e-6)
    assert table.log_convex_cap == 0.0 and table.log_convex_reach > 5.0
    for b in law.torque(gamma):
        glo, ghi, dlo, dhi = table.bounds(np.zeros(1), np.array([b]))
        t = np.linspace(0.0, b, 9)
        k, dk = table.point(t[1:])
        assert np.all(dlo <= dk) and np.all(dk <= dhi) and dlo <= right[0] <= dhi
        assert np.all(glo <= k) and np.all(k <= ghi)
    # across 0 the signed slope takes both sides
    _, _, dlo, dhi = table.bounds(np.array([-1e-6]), np.array([1e-6]))
    assert dlo <= right[0] and -right[0] <= dhi


#: The closed-form laws of the second-order forms (``_tables._SMOOTH_LAWS``).
SMOOTH_LAWS = {
    "paper": vsmlab.paper_spring,
    "linear": lambda: vsmlab.model.LinearSpring(k=4.0, gamma_max=1.5),
    "cubic": lambda: vsmlab.model.CubicSpring(k1=2.0, k3=3.0, gamma_max=1.2),
    "exponential": lambda: vsmlab.model.ExponentialSpring(k=1.0, a=1.5, gamma_max=1.5),
}


@pytest.mark.parametrize("name", list(SMOOTH_LAWS))
def test_a_closed_form_laws_curvature_enclosure_holds_its_second_derivative(name):
    """The enclosure of ``kappa''(tau)`` of a closed-form law's table over random torque intervals (of one cell and
    below, up to the whole range) holds the second differences of the law's exact slopes inside them, and is finite:
    these laws' ``kappa`` is smooth, at 0 too (``s''(0) = 0``: no kink of the even extension, which would turn the
    forms off for an interval across 0)."""
    law = SMOOTH_LAWS[name]()
    table = kappa_table(law)
    assert table.smooth
    cap = table.cap
    rng = np.random.default_rng(7)
    n = 400
    width = cap * 10.0 ** rng.uniform(-5, 0, n)
    lo = rng.uniform(-cap, cap, n)
    hi = np.minimum(lo + width, cap)
    c_lo, c_hi, smooth = table.curvature_bounds(lo, hi)
    kink = table.slopes[0] != 0.0  # g'(0+)
    crosses = (lo <= 0) & (hi >= 0)
    assert not kink and np.all(smooth) and np.any(crosses)
    assert np.all(np.isfinite(c_lo) & np.isfinite(c_hi) & (c_lo <= c_hi))
    gamma_of = lambda t: law.inverse(np.abs(t), clip=True)  # noqa: E731
    for i in np.flatnonzero(smooth):
        t = np.linspace(lo[i], hi[i], 41)
        # kappa'(t) = s''(gamma) / s'(gamma) * sign(t) (kappa even in t); kappa'' by differences of kappa'
        g = gamma_of(t)
        dk = law.curvature(g) / law.stiffness(g) * np.sign(t)
        h = np.diff(t)
        ok = h > 1e-9 * cap
        d2 = np.diff(dk)[ok] / h[ok]
        scale = 1e-6 * (np.abs(c_lo[i]) + np.abs(c_hi[i]) + 1.0)
        assert np.all(d2 >= c_lo[i] - scale) and np.all(d2 <= c_hi[i] + scale), (name, lo[i], hi[i])


def test_tables_without_a_curvature_enclosure_say_so():
    """A measured law (kinks at its knots), a user's callable law and a VIA's optimum have no curvature
    enclosure: ``curvature_bounds`` is infinite and not smooth, so the second-order forms stay off."""
    from .test_certified import kinked_fitted_spring

    softening = LAWS["softening"]()
    tables = [kappa_table(kinked_fitted_spring()), kappa_table(softening)]
    tables += list(build_via_tables(vsmlab.paper_spring(), 512, kappa_table(vsmlab.paper_spring())))
    for table in tables:
        assert not table.smooth
        c_lo, c_hi, smooth = table.curvature_bounds(np.array([0.1]), np.array([0.2]))
        assert c_lo[0] == -np.inf and c_hi[0] == np.inf and not smooth[0]
