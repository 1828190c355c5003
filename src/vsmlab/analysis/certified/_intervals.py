"""Interval arithmetic and per-table helpers of the certified optimiser's NumPy side.

The compiled kernels (:mod:`._kernels`) carry their own scalar versions of these operations; what is here is
what the search driver, the exact path's certificate and the directional quantities use on whole arrays.
"""

from __future__ import annotations

import numpy as np

__all__ = ["table_groups", "per_group", "interval_product", "interval_square", "signed_sum", "det3"]


def table_groups(tables):
    """Columns of each distinct table: ``[(table, cols)]``."""
    seen = {}
    for j, t in enumerate(tables):
        seen.setdefault(id(t), (t, []))[1].append(j)
    return [(t, np.array(cols, dtype=np.intp)) for t, cols in seen.values()]


def per_group(groups, shape, fn):
    """Apply ``fn(table, cols)`` -> tuple of arrays (..., len(cols)) per group into full (..., p) arrays."""
    outs = None
    for table, cols in groups:
        vals = fn(table, cols)
        if outs is None:
            outs = [np.empty(shape) for _ in vals]
        for o, v in zip(outs, vals):
            o[..., cols] = v
    return outs


def interval_product(alo, ahi, blo, bhi):
    """Interval product ``[alo, ahi] * [blo, bhi]``."""
    p1, p2, p3, p4 = alo * blo, alo * bhi, ahi * blo, ahi * bhi
    return np.minimum(np.minimum(p1, p2), np.minimum(p3, p4)), np.maximum(np.maximum(p1, p2), np.maximum(p3, p4))


def interval_square(lo, hi):
    """Interval square."""
    a, b = lo * lo, hi * hi
    return np.where((lo <= 0) & (hi >= 0), 0.0, np.minimum(a, b)), np.maximum(a, b)


def signed_sum(klo, khi, w):
    """Range of ``sum_j k_j w_j`` for ``k_j`` in ``[klo_j, khi_j]`` and fixed signed weights ``w``."""
    return (np.sum(np.where(w >= 0, klo, khi) * w, axis=-1), np.sum(np.where(w >= 0, khi, klo) * w, axis=-1))


def det3(K00, K01, K02, K11, K12, K22):
    """Determinant and leading 2x2 minor of symmetric 3x3 matrices from their upper-triangle entries."""
    minor2 = K00 * K11 - K01 * K01
    det = K00 * (K11 * K22 - K12 * K12) - K01 * (K01 * K22 - K12 * K02) + K02 * (K01 * K12 - K11 * K02)
    return det, minor2
