"""The control ranges of a platform (issue 23: "platforms with their 3x3 K_x and the characteristic length"):
``k_d``, ``lambda_min``, ``lambda_max`` and the anisotropy of ``K' = D K_X D``, ``D = diag(1, 1, 1/L)``, over the
preload (SPEC section 12).

- **brute force**: random feasible control vectors ``z`` of every pose (and, for a 1-D space, a fine grid over its
  interval): no sampled value beyond a certified bound, and every reported extreme reproduced from its ``z``;
- a pose alone and in a batch give the same result, bit for bit;
- the symmetry of ``4R^RR`` with a symmetric platform: a quarter turn of the pose (and of ``k_d``'s direction)
  keeps every range;
- at the centre of that design every spring holds the same torque along the preload, so the anisotropy is the
  same at every preload: certified too (the ties of ``_platform_control.spring_ties``).
"""

from __future__ import annotations

import math
import os

import numpy as np
import pytest

import vsmlab
from vsmlab import Leg, Mechanism, Passive, SEA, VIA
from vsmlab.analysis import configure, directional_range, workspace
from vsmlab.analysis.certified import DIRECTIONAL_QUANTITIES, estimate_seconds
from vsmlab.analysis.certified._platform_control import platform_values, scaled_space, spring_ties
from vsmlab.analysis.certified._spring_space import initial_box, spring_space, spring_state
from vsmlab.io import load_spring_csv
from vsmlab.model import symmetric_bases

#: Samples pass certified bounds by at most a few 1e-15 relative (the bounds' round-off allowance is 1e-12 of
#: the box's stiffness scale); 1e-10 keeps four orders below the certificates' 1e-6, so a real excess is caught.
EPS = 1e-10
QUANTITIES = [("kdir", 30.0), ("lambda-min", None), ("lambda-max", None), ("anisotropy", None)]


def _measured():
    return load_spring_csv("examples/noisy_spring.csv", fit="monotone")


def _five_legs():
    legs = tuple(Leg(tuple(b), 0.4, 0.4, SEA(vsmlab.paper_spring()), Passive()) for b in symmetric_bases(5, 0.5))
    return Mechanism(legs, "5R^RR", 0.1)


#: name: (mechanism, kinematic solution, load, geometric term, orientation in degrees)
CASES = {
    "4R^RR": (lambda: vsmlab.design("4R^RR", r=0.4, l=0.4, e=0.5, platform=0.1), (1, 1, 1, 1), None, False, 0.0),
    "4R^RR moment": (lambda: vsmlab.design("4R^RR", r=0.4, l=0.4, e=0.5, platform=0.15), (1, 2, 1, 1),
                     (1.0, -3.0, 0.3), False, 10.0),
    "4R^RR geometric": (lambda: vsmlab.design("4R^RR", r=0.4, l=0.4, e=0.5, platform=0.1), (1, 1, 1, 1),
                        (5.0, 0.0), True, 0.0),
    "4R^RR measured": (lambda: vsmlab.design("4R^RR", r=0.4, l=0.4, e=0.5, platform=0.1).replace_springs(_measured()),
                       (1, 1, 1, 1), None, False, 0.0),
    "2R^R^R load": (lambda: vsmlab.design("2R^R^R", platform=0.1), (1, 1), (0.0, -2.0), False, -20.0),
    "5R^RR (m = 2)": (_five_legs, (1,) * 5, (0.0, -3.0, 0.1), False, 10.0),
}


#: ``make verify`` sets 10^4 poses per case (VSMLAB_BULK_POSES, as for the 2-DOF ranges); ``make test`` takes a few.
BULK = int(os.environ.get("VSMLAB_BULK_POSES", "0"))
#: A 2-D space's poses under ``make verify``: its anisotropy costs some 0.4 s per pose.
BULK_2D = 200


def _poses(case, n, seed=0):
    build, sol, load, geo, phi = CASES[case]
    mech = build()
    if BULK:
        n = min(BULK, BULK_2D) if "m = 2" in case else BULK
    ws = workspace(mech, sol, 401 if BULK else 41, orientation=math.radians(phi))  # 401: over 10^4 points
    rng = np.random.default_rng(seed)
    idx = np.sort(rng.choice(ws.n_points, size=min(n, ws.n_points), replace=False))
    return ws.config.subset(idx), load, geo


def _brute(config, quantity, direction, load, geometric, samples, rng):
    """The least and largest sampled value at every pose, shape (N,) each (+inf and -inf where no sample is
    feasible)."""
    ss = scaled_space(spring_space(config, load=load, geometric=geometric), config.mechanism.characteristic_length)
    c, h = initial_box(ss)
    N, m = ss.n_poses, ss.m
    lo, hi = np.full(N, np.inf), np.full(N, -np.inf)
    unit = rng.uniform(-1.0, 1.0, (samples, m))
    if m == 1:
        unit = np.concatenate([unit, np.linspace(-1.0, 1.0, samples)[:, None]])
    chunk = max(1, 200_000 // len(unit))
    for i in range(0, N, chunk):
        rows = np.arange(i, min(i + chunk, N))
        z = (c[rows, None, :] + h[rows, None, :] * unit[None]).reshape(-1, m)
        pose = np.repeat(rows, len(unit))
        ok = ss.feasible(pose, z, 0.0)
        K = spring_state(ss, pose[ok], z[ok], energy=False, derivatives=False).K
        d = None
        if direction is not None:
            a = math.radians(direction)
            d = np.tile([math.cos(a), math.sin(a), 0.0], (int(ok.sum()), 1))
        v = platform_values(K, quantity, d)
        np.minimum.at(lo, pose[ok], v)
        np.maximum.at(hi, pose[ok], v)
    # a pose without a feasible sample gives +inf and -inf: they pass every bound check, as they should
    return lo, hi


@pytest.mark.parametrize("case", list(CASES))
def test_platform_ranges_against_brute_force(case):
    config, load, geo = _poses(case, 6 if "m = 2" in case else 8)
    rng = np.random.default_rng(1)
    for quantity, direction in QUANTITIES:
        if "m = 2" in case and quantity in ("lambda-min", "anisotropy"):
            continue  # slow in 2-D: the two below run them
        rng_q = directional_range(config, quantity, direction=direction, load=load, geometric=geo)
        f = rng_q.feasible
        assert np.all(f), f"{case} {quantity}: a sampled workspace pose that holds the load reported infeasible"
        lo, hi = _brute(config, quantity, direction, load, geo, 500 if BULK else 2000, rng)
        with np.errstate(invalid="ignore"):
            assert np.all(lo >= rng_q.minimum.bound * (1 - EPS) - EPS), f"{case} {quantity}: below the lower bound"
            assert np.all(hi <= rng_q.maximum.bound * (1 + EPS) + EPS), f"{case} {quantity}: above the upper bound"
        # the extremes are reproduced from their z (exactly: the same evaluation)
        ss = scaled_space(spring_space(config, load=load, geometric=geo), config.mechanism.characteristic_length)
        for ext in (rng_q.minimum, rng_q.maximum):
            K = spring_state(ss, np.arange(config.n_poses), ext.z, energy=False, derivatives=False).K
            d = None if direction is None else np.tile([math.cos(math.radians(direction)),
                                                        math.sin(math.radians(direction)), 0.0], (config.n_poses, 1))
            np.testing.assert_array_equal(platform_values(K, quantity, d), ext.value)
            assert ext.K.shape == (config.n_poses, 3, 3)
        assert np.all(rng_q.certified), f"{case} {quantity}: {np.count_nonzero(~rng_q.certified)} not certified"
        with np.errstate(invalid="ignore"):
            gap = np.fmax(rng_q.minimum.gap / np.abs(rng_q.minimum.value),
                          rng_q.maximum.gap / np.abs(rng_q.maximum.value))
            # (an anisotropy of +inf at both, an indefinite K', gives NaN here: nothing to compare)
            excess = np.fmax(np.nanmax((rng_q.minimum.bound - lo) / np.abs(lo), initial=-np.inf),
                             np.nanmax((hi - rng_q.maximum.bound) / np.abs(hi), initial=-np.inf))
        assert np.all((gap <= 1e-6 * (1 + 1e-6)) | ~rng_q.certified | np.isinf(rng_q.maximum.value))
        print(f"\nplatform {case} {quantity}: {config.n_poses} poses; certified {int(rng_q.certified.sum())}; "
              f"brute force beyond a bound, relative: {excess:.1e} (<= 0 or round-off); worst gap "
              f"{np.nanmax(np.where(rng_q.certified, gap, np.nan), initial=0.0):.2g}")


@pytest.mark.parametrize("quantity", ["lambda-min", "anisotropy"])
def test_a_two_dimensional_platform_space_against_brute_force(quantity):
    config, load, geo = _poses("5R^RR (m = 2)", 3, seed=2)
    rng_q = directional_range(config, quantity, load=load)
    lo, hi = _brute(config, quantity, None, load, geo, 4000, np.random.default_rng(3))
    assert np.all(lo >= rng_q.minimum.bound * (1 - EPS)) and np.all(hi <= rng_q.maximum.bound * (1 + EPS))
    assert np.all(rng_q.minimum.bound <= rng_q.minimum.value) and np.all(rng_q.maximum.bound >= rng_q.maximum.value)
    # within its budget (16,384 live boxes in 2-D, _platform_control.live_budget)
    assert np.all(rng_q.certified), f"{np.count_nonzero(~rng_q.certified)} of {config.n_poses} not certified"
    print(f"\nplatform 5R^RR (m = 2) {quantity}: {config.n_poses} poses; certified {int(rng_q.certified.sum())}")


def test_a_pose_alone_equals_the_pose_in_a_batch():
    config, load, geo = _poses("4R^RR moment", 5, seed=4)
    for quantity, direction in QUANTITIES:
        batch = directional_range(config, quantity, direction=direction, load=load)
        for i in (0, 3):
            alone = directional_range(config.subset(np.array([i])), quantity, direction=direction, load=load)
            for a, b in ((alone.minimum, batch.minimum), (alone.maximum, batch.maximum)):
                np.testing.assert_array_equal(a.value, b.value[i:i + 1])
                np.testing.assert_array_equal(a.bound, b.bound[i:i + 1])
                np.testing.assert_array_equal(a.z, b.z[i:i + 1])
            assert alone.certified[0] == batch.certified[i]


def test_a_quarter_turn_of_a_symmetric_platform_keeps_every_range():
    mech = vsmlab.design("4R^RR", r=0.4, l=0.4, e=0.5, platform=0.1)
    x = np.array([[0.06, -0.03, math.radians(8.0)], [-0.1, 0.04, math.radians(-5.0)]])
    turned = np.stack([-x[:, 1], x[:, 0], x[:, 2]], axis=1)  # (x, y) rotated by 90 degrees, phi kept
    a, b = configure(mech, x, (1, 1, 1, 1)), configure(mech, turned, (1, 1, 1, 1))
    for quantity, direction in QUANTITIES:
        ra = directional_range(a, quantity, direction=direction, load=(0.0, -2.0))
        turned_load = (2.0, 0.0)  # the load turned with the pose
        rb = directional_range(b, quantity, direction=None if direction is None else direction + 90.0,
                               load=turned_load)
        for ea, eb in ((ra.minimum, rb.minimum), (ra.maximum, rb.maximum)):
            np.testing.assert_allclose(ea.value, eb.value, rtol=3e-6)


def test_the_centre_of_a_symmetric_platform_is_certified():
    """Every spring holds the same torque along the preload there: ``K' = kappa(t) M`` and the anisotropy is the
    same at every preload, which a bound that lets the springs' stiffnesses change apart never proves."""
    mech = vsmlab.design("4R^RR", r=0.4, l=0.4, e=0.5, platform=0.1)
    cfg = configure(mech, [[0.0, 0.0, 0.0], [0.0, 0.0, 0.2]], (1, 1, 1, 1))
    ss = scaled_space(spring_space(cfg), mech.characteristic_length)
    ref, sign = spring_ties(ss)
    assert ref.tolist() == [[0, 0, 0, 0]] * 2 and np.all(np.abs(sign) == 1)
    for quantity in ("anisotropy", "lambda-min", "lambda-max"):
        r = directional_range(cfg, quantity)
        assert np.all(r.certified), quantity
    r = directional_range(cfg, "anisotropy")
    np.testing.assert_allclose(r.minimum.value, r.maximum.value, rtol=1e-12)


def test_a_platform_with_vias_and_no_preload_space():
    """3 VIA legs: no preload, three co-contractions (m = 3); ``k_d`` and the eigenvalues are certified."""
    legs = tuple(Leg(tuple(b), 0.5, 0.5, VIA(), Passive()) for b in symmetric_bases(3, 0.5))
    mech = Mechanism(legs, "3R^2RR", 0.1)
    ws = workspace(mech, (1, 1, 1), 31)
    cfg = ws.config.subset(np.arange(0, ws.n_points, max(1, ws.n_points // 3))[:3])
    for quantity, direction in QUANTITIES[:3]:
        r = directional_range(cfg, quantity, direction=direction)
        assert r.minimum.z.shape == (cfg.n_poses, 3) and np.all(r.certified), quantity
        lo, hi = _brute(cfg, quantity, direction, None, False, 3000, np.random.default_rng(5))
        assert np.all(lo >= r.minimum.bound * (1 - EPS)) and np.all(hi <= r.maximum.bound * (1 + EPS))


def test_every_quantity_has_a_platform_cost_figure():
    mech = vsmlab.design("4R^RR", platform=0.1)
    for quantity in DIRECTIONAL_QUANTITIES:
        free = estimate_seconds([(mech, 1)], 0, None, False, quantity=quantity, poses=1000, cores=2)
        loaded = estimate_seconds([(mech, 1)], 0, (0.0, -5.0), False, quantity=quantity, poses=1000, cores=2)
        assert 0 < free.seconds <= loaded.seconds
        assert "platform" in loaded.reason
