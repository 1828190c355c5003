"""The exact path's edge certificate: the enclosures of a law's NumPy table, and the certificate they give.

:meth:`~vsmlab.model.TorqueStiffnessTable.enclosure` bounds ``kappa`` and ``d kappa / d tau`` over torque
intervals.  Here it must contain dense samples of the true law (``s'(s^-1(tau))`` and ``s''/s'`` with ``s^-1``
by Newton) for every kind of law, and the same check must catch enclosures that are deliberately too narrow.
On the exact path the certified maximum (``ln det`` plus its gap) must stay above a dense scan of the feasible
polygon's boundary, also when the search is hobbled, and fall below it with a broken enclosure.
"""

import numpy as np
import pytest

import vsmlab
from vsmlab.analysis import stiffness_range, workspace
from vsmlab.analysis.certified import _exact
from vsmlab.model import (CubicSpring, ExponentialSpring, LinearSpring, MeasuredSpring, SineCubicSpring,
                          TorqueStiffnessTable, paper_spring)

# a measured law: samples of the paper's law (its PCHIP's curvature jumps at every sample, a kink of kappa')
_G = np.linspace(0.0, np.pi, 9)
LAWS = [paper_spring(), LinearSpring(k=3.0), CubicSpring(k1=2.0, k3=0.5, gamma_max=2.0),
        ExponentialSpring(k=0.5, a=1.5, gamma_max=2.5), SineCubicSpring(a=2.0, b=0.3, gamma_max=1.5),
        MeasuredSpring(_G, paper_spring().torque(_G))]


def _intervals(law, n, rng):
    """``n`` random signed torque intervals of every scale: a few cells wide to the whole range, some across 0."""
    T = law.torque_max
    centre = rng.uniform(-T, T, n)
    width = T * 10.0 ** rng.uniform(-6, 0.3, n)
    return np.clip(centre - width / 2, -T, T), np.clip(centre + width / 2, -T, T)


def _violations(law, enclosure, lo, hi, samples=200):
    """How far the true law leaves ``enclosure(lo, hi)`` on dense samples of each interval (positive: outside).

    Returns the largest excess of the values and of the slopes, each relative to the law's scale."""
    k_lo, k_hi, d_lo, d_hi = enclosure(lo, hi)
    s = np.linspace(0.0, 1.0, samples)
    tau = lo[:, None] + (hi - lo)[:, None] * s[None, :]
    g = law.inverse(tau, clip=True)
    k = law.stiffness(g)
    dk = law.curvature(g) / k
    # kappa is even: its slope is odd, and at tau = 0 it is 0 (the mean of both sides for a kinked law)
    dk = np.where(tau == 0.0, 0.0, dk)
    k_scale, d_scale = np.max(np.abs(k)), max(np.max(np.abs(dk)), 1e-300)
    excess_k = np.maximum(k_lo[:, None] - k, k - k_hi[:, None]).max() / k_scale
    excess_d = np.maximum(d_lo[:, None] - dk, dk - d_hi[:, None]).max() / d_scale
    return excess_k, excess_d


@pytest.mark.parametrize("law", LAWS, ids=lambda s: s.describe()[:40])
def test_enclosure_contains_the_law(law):
    table = law.torque_stiffness_table()
    lo, hi = _intervals(law, 3000, np.random.default_rng(0))
    excess_k, excess_d = _violations(law, table.enclosure, lo, hi)
    assert excess_k <= 0.0 and excess_d <= 0.0, (excess_k, excess_d)


@pytest.mark.parametrize("law", LAWS[:1], ids=lambda s: s.describe()[:40])
def test_enclosure_is_tight(law):
    """Over short intervals the enclosures close on the law: widths shrink with the interval."""
    table = law.torque_stiffness_table()
    for width, bound in ((1e-1, 2e-2), (1e-3, 2e-4), (1e-5, 2e-6)):
        lo = np.linspace(0.5, law.torque_max - 1.0, 200)
        k_lo, k_hi, d_lo, d_hi = table.enclosure(lo, lo + width)
        assert np.max(k_hi - k_lo) <= bound * 25 and np.max(d_hi - d_lo) <= bound * 1.0 + 1e-9


def test_enclosure_shapes_and_clipping():
    table = paper_spring().torque_stiffness_table()
    T = table.torque_max
    out = table.enclosure(np.zeros((0, 3)), np.zeros((0, 3)))
    assert all(o.shape == (0, 3) for o in out)
    k_lo, k_hi, d_lo, d_hi = table.enclosure(np.array([-2 * T, T]), np.array([-T, 2 * T]))  # beyond the table
    kT = float(paper_spring().stiffness(np.pi))
    assert np.all(k_lo <= kT) and np.all(k_hi >= kT)
    # across 0 the signed slope takes both signs
    k_lo, k_hi, d_lo, d_hi = table.enclosure(np.array([-1.0]), np.array([2.0]))
    assert d_lo[0] < 0 < d_hi[0] and k_lo[0] <= 5.0 <= k_hi[0]


def _narrow(table, margin):
    """A broken enclosure: the honest one shrunk about its centre to ``margin`` of its width."""

    def enclosure(lo, hi):
        k_lo, k_hi, d_lo, d_hi = TorqueStiffnessTable.enclosure(table, lo, hi)
        kc, dc = 0.5 * (k_lo + k_hi), 0.5 * (d_lo + d_hi)
        return (kc - margin * (kc - k_lo), kc + margin * (k_hi - kc), dc - margin * (dc - d_lo),
                dc + margin * (d_hi - dc))

    return enclosure


@pytest.mark.parametrize("law", [LAWS[0], LAWS[-1]], ids=lambda s: s.describe()[:40])
def test_the_check_catches_a_narrow_enclosure(law):
    """The containment check has teeth: an enclosure at half its width, or without the table's error
    allowance on a kinked law, leaves the law somewhere."""
    table = law.torque_stiffness_table()
    lo, hi = _intervals(law, 3000, np.random.default_rng(0))
    assert max(_violations(law, _narrow(table, 0.5), lo, hi)) > 0


def test_errors_are_measured_once_and_small():
    table = paper_spring().torque_stiffness_table()
    value_error, slope_error = table.errors()
    assert table.errors() == (value_error, slope_error)
    assert 0 < value_error < 1e-10 * 25 and 0 < slope_error < 1e-8


# --------------------------------------------------------------------------------------------------
# the certificate on the exact path
# --------------------------------------------------------------------------------------------------
def _boundary_max(config, space, rays=20_000):
    """The largest exact ``ln det K_x`` over a dense scan of the feasible polygon's boundary (rays from 0)."""
    mech = config.mechanism
    caps = np.array([c.joint.torque_capacity() for c in mech.actuated])
    a = space.basis / caps[None, :, None]  # (N, p, 2)
    th = np.linspace(0.0, 2 * np.pi, rays, endpoint=False)
    d = np.stack([np.cos(th), np.sin(th)], axis=-1)  # (R, 2)
    r = 1.0 / np.max(np.abs(np.einsum("npd,rd->nrp", a, d)), axis=-1)  # (N, R)
    u = r[..., None] * d[None]  # (N, R, 2)
    tau = np.einsum("npd,nrd->nrp", space.basis, u)
    tau = np.clip(tau, -caps, caps)
    k = np.stack([c.joint.spring.stiffness(c.joint.spring.inverse(tau[..., j], clip=True))
                  for j, c in enumerate(mech.actuated)], axis=-1)
    K = np.einsum("npi,nrp,npj->nrij", config.A, k, config.A)
    return np.max(np.linalg.slogdet(K)[1], axis=1)


@pytest.fixture(scope="module")
def poses():
    """Poses of the two Table 1 designs with a 2-D preload space (2R^R^R and 4R^RR, geometry B) where the
    certificate needs its chord bounds (their maxima lie inside an edge: gap above 1e-8), and every 97th pose."""
    out = []
    for name, sol in (("2R^R^R", (1, 1)), ("4R^RR", (2, 1, 2, 1))):
        config = workspace(vsmlab.design(name, r=0.4, l=0.4, e=0.5), sol, 201).config
        gap = stiffness_range(config, method="exact").maximum.gap
        keep = (gap > 1e-8) | (np.arange(gap.size) % 97 == 0)
        assert 5 <= np.sum(gap > 1e-8) <= 50
        out.append(config.subset(keep))
    return out


def _certified_max(config):
    from vsmlab.analysis import preload_space

    rng = stiffness_range(config, method="exact")
    space = preload_space(config, "consistent")
    assert space.dim == 2
    return rng, _boundary_max(config, space)


def test_certificate_holds(poses):
    for config in poses:
        rng, dense = _certified_max(config)
        assert np.all(rng.certified) and np.all(rng.maximum.gap <= 1e-6 * (1 + 1e-6))
        bound = rng.maximum.lndet + rng.maximum.gap
        # the dense scan is a lower estimate of the maximum; the certified bound must not be below it
        assert np.all(bound >= dense - 1e-12 * np.abs(dense)), np.min(bound - dense)
        # and the found maximum is the scan's to its resolution
        assert np.all(rng.maximum.lndet >= dense - 1e-6)


def test_certificate_covers_a_hobbled_search(poses, monkeypatch):
    """Without the refinement of local maxima the edge search stops at its samples; the certificate must
    then find what it missed (halving the intervals the bounds leave open), not certify a sample."""
    monkeypatch.setattr(_exact, "REFINE_ITERATIONS", 0)
    for config in poses:
        rng, dense = _certified_max(config)
        bound = rng.maximum.lndet + rng.maximum.gap
        assert np.all(bound >= dense - 1e-12 * np.abs(dense)), np.min(bound - dense)


def test_certificate_fails_with_a_broken_enclosure(poses, monkeypatch):
    """The same check catches a broken enclosure: stiffness and slope enclosed by points (their centres) make
    the determinant's slope a point too, and the chord bound certifies the larger end of an interval whose
    maximum is inside, below the true maximum."""
    monkeypatch.setattr(_exact, "REFINE_ITERATIONS", 0)
    honest = TorqueStiffnessTable.enclosure

    def pointlike(self, lo, hi):
        k_lo, k_hi, d_lo, d_hi = honest(self, lo, hi)
        k_mid, d_mid = 0.5 * (k_lo + k_hi), 0.5 * (d_lo + d_hi)
        return k_mid, k_mid, d_mid, d_mid

    monkeypatch.setattr(TorqueStiffnessTable, "enclosure", pointlike)
    short = []
    for config in poses:
        rng, dense = _certified_max(config)
        bound = rng.maximum.lndet + rng.maximum.gap
        short.append(np.min(bound - dense))
    assert min(short) < -1e-8, short
