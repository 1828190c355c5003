"""The table shortcuts of the exact path give what the long ways give, bit for bit.

``TorqueStiffnessTable.value`` (no slope) against the first result of ``__call__``; the sparse table of range
maxima that bounds the table's curvature over an interval against a plain maximum over the cells it meets;
``enclosure`` against the same bounds computed with ``np.maximum.reduceat`` as before the shortcut.
"""

import numpy as np
import pytest

from vsmlab.model import CubicSpring, MeasuredSpring, paper_spring
from vsmlab.model._spring_tables import _range_max, _range_max_levels

_G = np.linspace(0.0, np.pi, 9)
LAWS = [paper_spring(), CubicSpring(k1=2.0, k3=0.5, gamma_max=2.0), MeasuredSpring(_G, paper_spring().torque(_G))]


@pytest.mark.parametrize("law", LAWS, ids=lambda s: s.describe()[:30])
def test_value_is_the_value_of_call(law):
    table = law.torque_stiffness_table()
    T = table.torque_max
    tau = np.random.default_rng(1).uniform(-1.2 * T, 1.2 * T, (3, 500, 7))
    tau[0, :4, 0] = [0.0, -0.0, T, -T]
    k, _ = table(tau)
    value = table.value(tau)
    assert value.shape == tau.shape and value.tobytes() == k.tobytes()
    assert table.value(np.float64(0.5)).tobytes() == table(np.float64(0.5))[0].tobytes()  # 0-d


@pytest.mark.parametrize("n", [1, 2, 3, 7, 64, 4096])
def test_range_max_is_the_maximum_over_the_range(n):
    rng = np.random.default_rng(n)
    values = np.abs(rng.standard_normal(n))
    levels = _range_max_levels(values)
    first = rng.integers(0, n, 3000)
    last = np.minimum(first + rng.integers(0, n, 3000) // rng.integers(1, 50, 3000), n - 1)
    expected = np.array([values[a:b + 1].max() for a, b in zip(first, last)])
    assert np.array_equal(_range_max(levels, first, last), expected)
    # a table of the values alone (no running maxima) is caught: ranges longer than a cell then differ
    flat = np.broadcast_to(values, levels.shape)
    if n >= 3:
        assert not np.array_equal(_range_max(flat, first, last), expected)


def _reduceat_curvature(table, lo, hi):
    """The curvature bound of ``enclosure`` as it was computed before the sparse table: ``reduceat``."""
    cap = table.torque_max
    lo, hi = np.clip(lo, -cap, cap), np.clip(hi, -cap, cap)
    a = np.where((lo <= 0) & (hi >= 0), 0.0, np.minimum(np.abs(lo), np.abs(hi)))
    b = np.maximum(np.abs(lo), np.abs(hi))
    ia, ib = table._table.cell_range(a, b)
    curvature = np.append(table._table.curvature_bounds(), 0.0)
    pairs = np.empty(2 * a.size, dtype=np.intp)
    pairs[0::2], pairs[1::2] = ia.ravel(), ib.ravel() + 1
    return np.maximum.reduceat(curvature, pairs)[0::2].reshape(a.shape)


@pytest.mark.parametrize("law", LAWS, ids=lambda s: s.describe()[:30])
def test_enclosure_curvature_bound_is_the_reduction(law):
    table = law.torque_stiffness_table()
    table.errors()
    T = table.torque_max
    rng = np.random.default_rng(2)
    centre = rng.uniform(-T, T, 4000)
    width = T * 10.0 ** rng.uniform(-7, 0.3, 4000)
    lo, hi = centre - width / 2, centre + width / 2
    cap = table.torque_max
    lo_c, hi_c = np.clip(lo, -cap, cap), np.clip(hi, -cap, cap)
    a = np.where((lo_c <= 0) & (hi_c >= 0), 0.0, np.minimum(np.abs(lo_c), np.abs(hi_c)))
    b = np.maximum(np.abs(lo_c), np.abs(hi_c))
    ia, ib = table._table.cell_range(a, b)
    assert np.array_equal(_range_max(table._errors[2], ia, ib), _reduceat_curvature(table, lo, hi))
