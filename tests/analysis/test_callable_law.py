"""A user's spring law given as Python callables: tabulated like every law (interpolated point values with
their certified error), so that the one compiled box arithmetic covers it (issue 22), and its extremes stay
certified and correct against brute force on the law itself.

The kinked law (a stiffness with a kink at ``gamma = 0.7``) is the case that used to keep exact point values
(its interpolant's error is far above 1e-11 near the kink) and so ran the NumPy box bounds; the cubic and
exponential laws are smooth.
"""

from __future__ import annotations

import numpy as np
import pytest

import vsmlab
from vsmlab.analysis import preload_space
from vsmlab.analysis.certified import joint_tables
from vsmlab.analysis.certified._problem import kernel_applies
from vsmlab.model import CallableSpring

from . import test_certified_bulk as bulk
from .test_certified import random_poses


def kinked_law():
    return CallableSpring(lambda g: 3.0 * g + np.sign(g) * np.maximum(np.abs(g) - 0.7, 0.0) ** 2,
                          lambda g: 3.0 + 2.0 * np.maximum(np.abs(g) - 0.7, 0.0), gamma_max=1.5, name="kinked")


def cubic_law():
    return CallableSpring(lambda g: 2.0 * g + 0.5 * g ** 3, lambda g: 2.0 + 1.5 * g ** 2, gamma_max=2.0,
                          name="cubic")


def exponential_law():
    return CallableSpring(lambda g: np.sign(g) * 0.8 * np.expm1(1.2 * np.abs(g)),
                          lambda g: 0.96 * np.exp(1.2 * np.abs(g)), gamma_max=1.8, name="exponential")


LAWS = {"kinked": kinked_law, "cubic": cubic_law, "exponential": exponential_law}


@pytest.mark.parametrize("law", list(LAWS))
def test_a_callable_laws_table_interpolates_with_a_certified_error(law):
    """The table's point values are the interpolant's (no exact evaluation), the compiled bounds cover it, and
    the interpolant's value error bounds its distance from the law's own ``kappa`` at 20,001 torques."""
    spring = LAWS[law]()
    mech = vsmlab.design("3R^RR").replace_springs(spring)
    for_max, for_min, _ = joint_tables(mech)
    assert not any(t.exact_points for t in for_max + for_min)
    assert kernel_applies(for_max, 2) and kernel_applies(for_min, 2)
    table = for_max[0]
    t = np.linspace(-table.cap, table.cap, 20001)
    g, _ = table.point(t)
    gamma = spring.inverse(np.abs(t), clip=True)
    exact = spring.stiffness(gamma)
    err = np.abs(g - exact)
    assert np.all(err <= table.value_error(t) + 1e-12 * np.abs(exact))
    if law == "kinked":  # the kink's cells are refined, which leaves an error of some 1e-8 (1e-4 without)
        assert table.refined is not None and table.value_error(t).max() <= 1e-7 * exact.max()


@pytest.mark.parametrize("law, design, solution, load, min_certified", [
    ("kinked", "3R^RR", (1, 1, 1), (1.0, -3.0), True),  # d = 1
    # d = 2: the minimum's gaps stay some 5e-5 here, as they did with the law's exact point values and the NumPy
    # bounds before (the same gaps to 1e-12: not the table's error, which is some 1e-8 in the kink's cells)
    ("kinked", "4R^RR", (1, 2, 1, 1), (0.0, -2.0), False),
    ("cubic", "4R^RR", (1, 1, 2, 1), (2.0, -1.0), True),
    ("exponential", "3R^RR", (2, 1, 1), (0.5, -2.0), True),
])
def test_a_callable_laws_extremes_are_certified_against_brute_force(law, design, solution, load, min_certified):
    """The certified maximum and minimum with a callable law: every pose certified, no brute-force sample (on
    the law itself) beyond the bounds, the values found as good as the brute force's to the tolerance."""
    mech = vsmlab.design(design).replace_springs(LAWS[law]())
    cfg = vsmlab.configure(mech, random_poses(mech, solution, 10, seed=3), solution)
    cfg = cfg.subset(cfg.valid)
    res = vsmlab.stiffness_range(cfg, load=load)
    assert res.method == "general"
    keep = res.feasible
    assert keep.sum() >= 6
    assert np.all(res.maximum.gap[keep] <= 1e-6 * (1 + 1e-9))
    assert np.all(res.certified[keep]) if min_certified else np.all(res.minimum.gap[keep] <= 1e-4)
    np.testing.assert_allclose(res.maximum.residual_force[keep], 0.0, atol=1e-9)
    sp = preload_space(cfg, "consistent", load)
    bmax, bmin = bulk.batched_brute_force(mech, cfg.A[keep], sp.basis[keep], sp.particular[keep], None,
                                          np.random.default_rng(5), draws=1500)
    assert np.nanmax(bmax - res.maximum.bound[keep]) <= 1e-9
    assert np.nanmax(res.minimum.bound[keep] - bmin) <= 1e-9
    assert np.nanmin(res.maximum.lndet[keep] - bmax) >= -1e-6
    assert np.nanmax(res.minimum.lndet[keep] - bmin) <= 1e-6
    # the reported values are the law's own: ln det K_x from the reported torques and the law's stiffness
    gamma = mech.actuated[0].joint.spring.inverse(res.maximum.torque[keep], clip=True)
    K = np.einsum("npi,np,npj->nij", cfg.A[keep], LAWS[law]().stiffness(gamma), cfg.A[keep])
    np.testing.assert_allclose(res.maximum.lndet[keep], np.log(np.linalg.det(K)), rtol=0, atol=1e-9)
