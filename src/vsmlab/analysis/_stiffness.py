"""Cartesian stiffness by the conservative congruence transformation (SPEC section 4).

``K_x = A^T K_q A`` with ``K_q = diag(k_1 .. k_p)``, plus the optional load-dependent (geometric) term
``sum_j tau_j H_j``.  Also the joint torques, stiffnesses and energy of the springs of a mechanism from
their deflections, and closed-form 2x2 determinants.
"""

from __future__ import annotations

import numpy as np

from ..model._mechanism import Mechanism

__all__ = [
    "cartesian_stiffness",
    "det_2x2",
    "lndet_2x2",
    "det_congruence",
    "pair_minors",
    "joint_torque",
    "joint_stiffness",
    "spring_energy",
    "eig_2x2",
]


def cartesian_stiffness(A, k, *, tau=None, hessians=None):
    """Cartesian stiffness ``K_x = A^T diag(k) A (+ sum_j tau_j H_j)``.

    Parameters
    ----------
    A : array-like, shape (N, p, 2)
        ``d q_a / d x``.
    k : array-like, shape (N, p) or (p,)
        Joint stiffnesses of the actuated coordinates.
    tau : array-like, shape (N, p), optional
        Joint torques; with ``hessians``, adds the geometric term.
    hessians : array-like, shape (N, p, 2, 2), optional
        ``H_j = d^2 q_j / d x^2`` (:func:`vsmlab.kinematics.actuated_hessians`).

    Returns
    -------
    K : ndarray, shape (N, 2, 2)
        Symmetric.
    """
    A = np.asarray(A, dtype=float)
    k = np.broadcast_to(np.asarray(k, dtype=float), A.shape[:-1])
    K = np.einsum("npi,np,npj->nij", A, k, A)
    if (tau is None) != (hessians is None):
        raise ValueError("the geometric term needs both tau and hessians")
    if tau is not None:
        K = K + np.einsum("np,npij->nij", np.asarray(tau, dtype=float), np.asarray(hessians, dtype=float))
        K = 0.5 * (K + np.swapaxes(K, -1, -2))
    return K


def det_2x2(K):
    """Determinants of 2x2 matrices, shape (..., 2, 2) -> (...)."""
    K = np.asarray(K, dtype=float)
    return K[..., 0, 0] * K[..., 1, 1] - K[..., 0, 1] * K[..., 1, 0]


def lndet_2x2(K):
    """``ln det K`` of 2x2 matrices, ``-inf`` where ``det K <= 0``; shape (..., 2, 2) -> (...)."""
    d = det_2x2(K)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(d > 0, np.log(np.where(d > 0, d, 1.0)), -np.inf)


def pair_minors(A):
    """Squared 2x2 minors ``m_ij^2 = (A_i x A_j)^2`` of the rows of ``A`` for ``i < j``.

    Parameters
    ----------
    A : array-like, shape (N, p, 2)

    Returns
    -------
    pairs : list of (i, j)
    m2 : ndarray, shape (N, P)
        ``P = p (p - 1) / 2`` squared minors in the order of ``pairs``.
    """
    A = np.asarray(A, dtype=float)
    p = A.shape[-2]
    pairs = [(i, j) for i in range(p) for j in range(i + 1, p)]
    ii = np.array([i for i, _ in pairs])
    jj = np.array([j for _, j in pairs])
    m = A[..., ii, 0] * A[..., jj, 1] - A[..., ii, 1] * A[..., jj, 0]
    return pairs, m * m


def det_congruence(m2, k, pairs):
    """``det(A^T diag(k) A) = sum_{i<j} k_i k_j m_ij^2`` (Cauchy-Binet), without forming ``K``.

    Parameters
    ----------
    m2 : array-like, shape (N, P)
        From :func:`pair_minors`.
    k : array-like, shape (N, ..., p)
        Joint stiffnesses; middle axes broadcast (e.g. candidates per pose).
    pairs : list of (i, j)

    Returns
    -------
    det : ndarray, shape (N, ...)
    """
    k = np.asarray(k, dtype=float)
    m2 = np.asarray(m2, dtype=float)
    m2 = m2.reshape(m2.shape[:1] + (1,) * (k.ndim - 2) + m2.shape[1:])
    out = 0.0
    for q, (i, j) in enumerate(pairs):
        out = out + k[..., i] * k[..., j] * m2[..., q]
    return out


def eig_2x2(K):
    """Eigenvalues (ascending) and eigenvectors of symmetric 2x2 matrices.

    Parameters
    ----------
    K : array-like, shape (..., 2, 2)

    Returns
    -------
    w : ndarray, shape (..., 2)
    v : ndarray, shape (..., 2, 2)
        Columns are unit eigenvectors.
    """
    w, v = np.linalg.eigh(np.asarray(K, dtype=float))
    return w, v


def _split(mech: Mechanism, deflections):
    """Yield (coordinate index, joint, deflection columns) for the flat spring deflection array."""
    col = 0
    for k, c in enumerate(mech.actuated):
        n = c.joint.n_springs
        yield k, c.joint, deflections[..., col:col + n]
        col += n


def _per_joint(mech: Mechanism, deflections, quantity: str):
    """``joint.torque`` or ``joint.stiffness`` of every actuated joint from its springs' deflections
    (one argument for an SEA, two for a VIA), stacked to shape (..., p)."""
    g = np.asarray(deflections, dtype=float)
    return np.stack([getattr(joint, quantity)(*np.moveaxis(cols, -1, 0)) for _, joint, cols in _split(mech, g)],
                    axis=-1)


def joint_torque(mech: Mechanism, deflections):
    """Net joint torques of the actuated coordinates from the spring deflections.

    Parameters
    ----------
    mech : Mechanism
    deflections : array-like, shape (..., n_springs)
        In the order of ``mech.spring_labels`` (a VIA has ``gamma_1`` then ``gamma_2``).

    Returns
    -------
    tau : ndarray, shape (..., p)
    """
    return _per_joint(mech, deflections, "torque")


def joint_stiffness(mech: Mechanism, deflections):
    """Joint stiffnesses of the actuated coordinates from the spring deflections.

    Parameters
    ----------
    mech : Mechanism
    deflections : array-like, shape (..., n_springs)

    Returns
    -------
    k : ndarray, shape (..., p)
    """
    return _per_joint(mech, deflections, "stiffness")


def spring_energy(mech: Mechanism, deflections):
    """Total energy stored in the springs.

    Parameters
    ----------
    mech : Mechanism
    deflections : array-like, shape (..., n_springs)

    Returns
    -------
    U : ndarray, shape (...)
    """
    g = np.asarray(deflections, dtype=float)
    total = 0.0
    for _, joint, cols in _split(mech, g):
        total = total + np.sum(joint.spring.energy(cols), axis=-1)
    return total
