r"""Determinants of congruences ``A^T diag(k) A`` for 2-DOF and 3-DOF mechanisms (``A`` of shape (N, p, m)).

By Cauchy-Binet

.. math:: \det(A^T \operatorname{diag}(k) A) = \sum_{|S| = m} \Big(\prod_{i \in S} k_i\Big) \det(A_S)^2,

over the ``m``-element subsets ``S`` of the actuated coordinates (``A_S`` the rows of ``S``): the determinant
is non-decreasing in every ``k_i >= 0``, which both optimisers rely on.  ``m = 2`` is the planar point
end-effector (pairs), ``m = 3`` a platform with orientation (triples).
"""

from __future__ import annotations

from itertools import combinations

import numpy as np

from ..errors import InputError

__all__ = ["subset_minors", "congruence_det", "lndet_spd", "congruence", "matrix_entries"]


def matrix_entries(m: int) -> list:
    """The upper-triangle entries ``(a, b)``, ``a <= b``, of an ``m x m`` symmetric matrix, row by row."""
    return [(a, b) for a in range(m) for b in range(a, m)]


def subset_minors(A):
    """Squared ``m x m`` minors of the rows of ``A`` over every ``m``-element subset of rows.

    Parameters
    ----------
    A : array-like, shape (N, p, m)
        ``d q_a / d x``, ``m`` in (2, 3).

    Returns
    -------
    subsets : list of tuple of int
        The ``C(p, m)`` row subsets in lexicographic order (pairs for ``m = 2``).
    m2 : ndarray, shape (N, C(p, m))
        ``det(A_S)^2`` in the order of ``subsets``.

    Raises
    ------
    InputError
        If ``m`` is not 2 or 3.
    """
    A = np.asarray(A, dtype=float)
    p, m = A.shape[-2:]
    subsets = list(combinations(range(p), m))
    if not subsets:
        return subsets, np.zeros(A.shape[:-2] + (0,))
    idx = np.array(subsets, dtype=np.intp)  # (C, m)
    if m == 2:
        ii, jj = idx[:, 0], idx[:, 1]
        d = A[..., ii, 0] * A[..., jj, 1] - A[..., ii, 1] * A[..., jj, 0]
    elif m == 3:
        r0, r1, r2 = A[..., idx[:, 0], :], A[..., idx[:, 1], :], A[..., idx[:, 2], :]
        d = np.sum(r0 * np.cross(r1, r2), axis=-1)
    else:
        raise InputError(f"Jacobians with {m} columns are not supported; allowed: 2 (x, y) or 3 (x, y, phi)")
    return subsets, d * d


def congruence_det(m2, k, subsets):
    """``det(A^T diag(k) A)`` by Cauchy-Binet from :func:`subset_minors`, without forming the matrix.

    Parameters
    ----------
    m2 : array-like, shape (N, C)
    k : array-like, shape (N, ..., p)
        Joint stiffnesses; middle axes broadcast.
    subsets : list of tuple of int

    Returns
    -------
    ndarray, shape (N, ...)
    """
    k = np.asarray(k, dtype=float)
    m2 = np.asarray(m2, dtype=float)
    m2 = m2.reshape(m2.shape[:1] + (1,) * (k.ndim - 2) + m2.shape[1:])
    out = 0.0
    for q, s in enumerate(subsets):
        term = k[..., s[0]]
        for i in s[1:]:
            term = term * k[..., i]
        out = out + term * m2[..., q]
    return out


def congruence(A, k):
    """``A^T diag(k) A`` for every pose and candidate.

    Parameters
    ----------
    A : ndarray, shape (N, p, m)
    k : ndarray, shape (N, S, p)

    Returns
    -------
    ndarray, shape (N, S, m, m)
    """
    m = A.shape[-1]
    K = np.empty(k.shape[:2] + (m, m))
    for a, b in matrix_entries(m):
        K[..., a, b] = np.sum(k * A[:, None, :, a] * A[:, None, :, b], axis=-1)
        K[..., b, a] = K[..., a, b]
    return K


def lndet_spd(K):
    """``ln det K`` of symmetric 2x2 or 3x3 matrices; ``-inf`` where ``K`` is not positive definite.

    Sylvester's criterion on the leading minors: ``K_11 > 0`` and ``det K > 0`` for 2x2 (``det K > 0`` alone
    also holds for a negative definite ``K``, which the geometric term can produce), and the 2x2 leading minor
    too for 3x3.  NaN entries give ``-inf`` too.  (:func:`~vsmlab.analysis.lndet_2x2` is this.)

    Parameters
    ----------
    K : array-like, shape (..., m, m)

    Returns
    -------
    ndarray, shape (...)
    """
    K = np.asarray(K, dtype=float)
    m = K.shape[-1]
    if m == 2:
        d = K[..., 0, 0] * K[..., 1, 1] - K[..., 0, 1] * K[..., 1, 0]
        ok = (K[..., 0, 0] > 0) & (d > 0)
    else:
        d = np.linalg.det(K) if K.size else np.zeros(K.shape[:-2])
        m2 = K[..., 0, 0] * K[..., 1, 1] - K[..., 0, 1] * K[..., 1, 0]
        ok = (K[..., 0, 0] > 0) & (m2 > 0) & (d > 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(ok, np.log(np.where(ok, d, 1.0)), -np.inf)
