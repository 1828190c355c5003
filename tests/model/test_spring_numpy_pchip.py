"""The measured law's NumPy interpolants (PCHIP, cubic Hermite, their derivatives and antiderivative) against
SciPy's, which stays the reference here: the same numbers bit for bit, and no SciPy import in production."""

import subprocess
import sys

import numpy as np
import pytest

from vsmlab.model import MeasuredSpring
from vsmlab.model._measured_spring import _hermite, _pchip

interpolate = pytest.importorskip("scipy.interpolate")


def _samples(seed, m, *, rising=True):
    rng = np.random.default_rng(seed)
    x = np.cumsum(rng.uniform(0.01, 0.5, m))
    x -= x[0]
    y = np.cumsum(rng.uniform(0.0 if not rising else 0.01, 2.0, m)) if rising else rng.normal(size=m)
    if rising:
        y -= y[0]
    return x, y


def _points(x, seed):
    """Inside, at the breaks, beyond both ends, and between breaks, with NaN."""
    rng = np.random.default_rng(seed)
    span = x[-1] - x[0]
    inside = rng.uniform(x[0], x[-1], 500)
    return np.concatenate([inside, x, [x[0] - 0.3 * span, x[-1] + 0.2 * span, np.nan, x[-1], x[0]]])


def _same(a, b):
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape
    np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("seed, m, rising", [(0, 2, True), (1, 3, True), (2, 30, True), (3, 201, True),
                                             (4, 12, False), (5, 7, False)])
def test_pchip_equals_scipy_bit_for_bit(seed, m, rising):
    x, y = _samples(seed, m, rising=rising)
    ref = interpolate.PchipInterpolator(x, y, extrapolate=True)
    ours = _pchip(x, y)
    _same(ours.c, ref.c)
    v = _points(x, seed)
    for nu in (0, 1, 2):
        r = ref.derivative(nu) if nu else ref
        o = ours.derivative(nu) if nu else ours
        _same(o(v), r(v))
    _same(ours.antiderivative().c, ref.antiderivative().c)
    _same(ours.antiderivative()(v), ref.antiderivative()(v))
    _same(ours(np.float64(x[1])), ref(np.float64(x[1])))  # 0-d in, 0-d out


@pytest.mark.parametrize("seed, m", [(0, 2), (1, 5), (2, 201)])
def test_cubic_hermite_equals_scipy_bit_for_bit(seed, m):
    x, y = _samples(seed, m)
    dydx = np.random.default_rng(seed + 10).uniform(0.1, 3.0, m)
    ref = interpolate.CubicHermiteSpline(x, y, dydx, extrapolate=True)
    ours = _hermite(x, y, dydx)
    _same(ours.c, ref.c)
    v = _points(x, seed)
    for nu in (0, 1, 2):
        _same((ours.derivative(nu) if nu else ours)(v), (ref.derivative(nu) if nu else ref)(v))
    _same(ours.antiderivative()(v), ref.antiderivative()(v))


def test_a_measured_law_is_scipys_pchip():
    g = np.linspace(0.0, 1.0, 11)
    law = MeasuredSpring(g, 5 * g + g ** 3 + 0.01 * np.sin(9 * g))
    ref = interpolate.PchipInterpolator(g, 5 * g + g ** 3 + 0.01 * np.sin(9 * g))
    v = np.linspace(-1.0, 1.0, 301)
    _same(law.torque(v), np.sign(v) * ref(np.abs(v)))
    _same(law.stiffness(v), ref.derivative(1)(np.abs(v)))
    _same(law.curvature(v), np.sign(v) * ref.derivative(2)(np.abs(v)))
    P = ref.antiderivative()
    _same(law.energy(v), P(np.abs(v)) - P(0.0))


def test_a_measured_law_imports_no_scipy():
    code = ("import sys, numpy as np\n"
            "from vsmlab.io import load_spring_csv\n"
            "law = load_spring_csv('examples/noisy_spring.csv', fit='monotone')\n"
            "law.energy(np.linspace(0, 1, 5)); law.inverse(np.linspace(0, 1, 5))\n"
            "from vsmlab.model import MeasuredSpring\n"
            "MeasuredSpring([0.0, 0.5, 1.0], [0.0, 1.0, 3.0]).energy(0.5)\n"
            "print(sorted(m for m in sys.modules if m.split('.')[0] == 'scipy'))\n")
    from pathlib import Path
    root = Path(__file__).resolve().parents[2]
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=root, check=True)
    assert out.stdout.strip() == "[]"
