"""Cartesian stiffness by the conservative congruence transformation (SPEC section 4).

``K_x = A^T K_q A`` with ``K_q = diag(k_1 .. k_p)``, plus the optional load-dependent (geometric) term
``sum_j tau_j H_j``.  Also the joint torques, stiffnesses and energy of the springs of a mechanism from
their deflections, and closed-form 2x2 determinants.
"""

from __future__ import annotations

import numpy as np

from ..model import Mechanism
from ._minors import congruence_det, lndet_spd, subset_minors

__all__ = [
    "cartesian_stiffness",
    "det_2x2",
    "lndet_2x2",
    "quadratic_form",
    "det_congruence",
    "pair_minors",
    "joint_torque",
    "joint_stiffness",
    "spring_energy",
    "eig_2x2",
]


def cartesian_stiffness(A, k, *, tau=None, hessians=None):
    r"""Cartesian stiffness ``K_x = A^T diag(k) A (+ sum_j tau_j H_j)``.

    The conservative congruence transformation of SPEC section 4, with the optional load-dependent
    (geometric) term:

    .. math:: K_x = A^T \operatorname{diag}(k) A + \sum_j \tau_j H_j

    where ``A = d q_a / d x`` and ``H_j = d^2 q_j / d x^2``.  The paper drops the second term (the motors
    keep the configuration), so it is added only when both ``tau`` and ``hessians`` are given.  For a
    platform (``m = 3``, pose ``(x, y, phi)``) ``K_x`` is 3x3, rows and columns in the order ``x, y, phi``:
    force per length, force (or moment per length) and moment per radian (SPEC section 12).

    Parameters
    ----------
    A : array-like, shape (N, p, m)
        ``d q_a / d x`` (``Configuration.A``), ``m`` = 2, or 3 for a platform.
    k : array-like, shape (N, p) or (p,) or scalar
        Joint stiffnesses of the actuated coordinates (broadcast to ``(N, p)``).
    tau : array-like, shape (N, p), optional
        Joint torques; with ``hessians``, adds the geometric term.
    hessians : array-like, shape (N, p, m, m), optional
        ``H_j = d^2 q_j / d x^2`` (:func:`vsmlab.analysis.actuated_hessians`).

    Returns
    -------
    K : ndarray, shape (N, m, m)
        Symmetric (the geometric term is symmetrised against round-off).

    Raises
    ------
    ValueError
        If only one of ``tau`` and ``hessians`` is given (a plain ``ValueError``, not a vsmlab error).

    See Also
    --------
    vsmlab.configure : Computes ``A`` at a batch of poses.
    vsmlab.stiffness_range : The extremes of ``ln det K_x`` over the preload.
    lndet_2x2 : ``ln det K_x``.

    Examples
    --------
    At the centre of ``3R^RR`` with unloaded springs of the paper (``s'(0) = 5``) the stiffness is
    isotropic:

    >>> import numpy as np
    >>> import vsmlab
    >>> cfg = vsmlab.configure(vsmlab.design("3R^RR"), [[0.0, 0.0], [0.2, 0.1]], (1, 1, 1))
    >>> K = vsmlab.cartesian_stiffness(cfg.A, 5.0)
    >>> print(np.round(K[0], 4))
    [[32.  0.]
     [ 0. 32.]]
    >>> print(np.round(np.linalg.eigvalsh(K[1]), 4))
    [  4.4238 118.0573]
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
    """Determinants of 2x2 matrices in closed form.

    Parameters
    ----------
    K : array-like, shape (..., 2, 2)
        Matrices, a batch of any leading shape.

    Returns
    -------
    ndarray, shape (...)
        ``K_00 K_11 - K_01 K_10``.
    """
    K = np.asarray(K, dtype=float)
    return K[..., 0, 0] * K[..., 1, 1] - K[..., 0, 1] * K[..., 1, 0]


def lndet_2x2(K):
    """``ln det K`` of 2x2 matrices, ``-inf`` where ``K`` is not positive definite.

    Parameters
    ----------
    K : array-like, shape (..., 2, 2)
        Stiffness matrices.

    Returns
    -------
    ndarray, shape (...)
        Natural log of the determinant; ``-inf`` where ``K_11 <= 0`` or ``det K <= 0`` (not positive definite)
        or ``K`` has NaN entries (no warning).

    See Also
    --------
    vsmlab.analysis._minors.lndet_spd : The same for 2x2 and 3x3 matrices.
    """
    return lndet_spd(K)


def pair_minors(A):
    """Squared 2x2 minors ``m_ij^2 = (A_i x A_j)^2`` of the rows of ``A`` for ``i < j``.

    Parameters
    ----------
    A : array-like, shape (N, p, 2)
        ``d q_a / d x``; row ``A_i`` belongs to actuated coordinate ``i``.

    Returns
    -------
    pairs : list of (int, int)
        The ``P = p (p - 1) / 2`` index pairs ``(i, j)``, ``i < j``, in lexicographic order.
    m2 : ndarray, shape (N, P)
        Squared minors ``(A_i0 A_j1 - A_i1 A_j0)^2`` in the order of ``pairs``.

    See Also
    --------
    det_congruence : Uses them.
    """
    return subset_minors(A)


def det_congruence(m2, k, pairs):
    r"""``det(A^T diag(k) A) = sum_{i<j} k_i k_j m_ij^2`` (Cauchy-Binet), without forming ``K``.

    .. math:: \det K = \det(A^T \operatorname{diag}(k) A) = \sum_{i<j} k_i k_j m_{ij}^2

    The determinant is thus non-decreasing in every ``k_i >= 0``, which the exact optimiser relies on.

    Parameters
    ----------
    m2 : array-like, shape (N, P)
        From :func:`pair_minors`.
    k : array-like, shape (N, ..., p)
        Joint stiffnesses; middle axes broadcast (e.g. candidates per pose).
    pairs : list of (int, int)
        From :func:`pair_minors`, matching the columns of ``m2``.

    Returns
    -------
    det : ndarray, shape (N, ...)
        ``det K`` for every pose and candidate.

    Examples
    --------
    >>> import numpy as np
    >>> import vsmlab
    >>> from vsmlab.analysis import det_congruence, pair_minors
    >>> cfg = vsmlab.configure(vsmlab.design("3R^RR"), [[0.2, 0.1]], (1, 1, 1))
    >>> pairs, m2 = pair_minors(cfg.A)
    >>> k = np.array([5.0, 7.0, 9.0])
    >>> K = vsmlab.cartesian_stiffness(cfg.A, k)
    >>> bool(np.isclose(det_congruence(m2, k[None], pairs)[0], np.linalg.det(K[0])))
    True
    """
    return congruence_det(m2, k, pairs)


def eig_2x2(K):
    """Eigenvalues (ascending) and eigenvectors of symmetric 2x2 matrices.

    Parameters
    ----------
    K : array-like, shape (..., 2, 2)
        Symmetric matrices (only the lower triangle is used, as by :func:`numpy.linalg.eigh`).

    Returns
    -------
    w : ndarray, shape (..., 2)
        Eigenvalues, ascending: the smallest and largest stiffness over end-effector directions.
    v : ndarray, shape (..., 2, 2)
        Columns are unit eigenvectors, ``v[..., :, i]`` for ``w[..., i]``.
    """
    w, v = np.linalg.eigh(np.asarray(K, dtype=float))
    return w, v


def _split(mech: Mechanism, deflections):
    """Yield (coordinate index, joint, deflection columns) for the flat spring deflection array.

    Parameters
    ----------
    mech : Mechanism
        Sets the order: one column per SEA, two per VIA, as in ``mech.spring_labels``.
    deflections : ndarray, shape (..., n_springs)
        Spring deflections.

    Yields
    ------
    k : int
        Index of the actuated coordinate.
    joint : Joint
        Its joint.
    cols : ndarray, shape (..., 1) or (..., 2)
        Its springs' deflections.
    """
    col = 0
    for k, c in enumerate(mech.actuated):
        n = c.joint.n_springs
        yield k, c.joint, deflections[..., col:col + n]
        col += n


def _per_joint(mech: Mechanism, deflections, quantity: str):
    """``joint.torque`` or ``joint.stiffness`` of every actuated joint from its springs' deflections.

    Parameters
    ----------
    mech : Mechanism
        The mechanism.
    deflections : array-like, shape (..., n_springs)
        In the order of ``mech.spring_labels``.
    quantity : {"torque", "stiffness"}
        The joint method to call (one argument for an SEA, two for a VIA).

    Returns
    -------
    ndarray, shape (..., p)
    """
    g = np.asarray(deflections, dtype=float)
    return np.stack([getattr(joint, quantity)(*np.moveaxis(cols, -1, 0)) for _, joint, cols in _split(mech, g)],
                    axis=-1)


def joint_torque(mech: Mechanism, deflections):
    """Net joint torques of the actuated coordinates from the spring deflections.

    For an SEA ``tau = s(gamma)``; for a VIA ``tau = s(gamma_1) - s(gamma_2)``.

    Parameters
    ----------
    mech : Mechanism
        The mechanism.
    deflections : array-like, shape (..., n_springs)
        In the order of ``mech.spring_labels`` (a VIA has ``gamma_1`` then ``gamma_2``).

    Returns
    -------
    tau : ndarray, shape (..., p)
        Net torques in the order of ``mech.actuated``.

    See Also
    --------
    joint_stiffness : The matching stiffnesses.
    """
    return _per_joint(mech, deflections, "torque")


def joint_stiffness(mech: Mechanism, deflections):
    """Joint stiffnesses of the actuated coordinates from the spring deflections.

    For an SEA ``k = s'(gamma)``; for a VIA ``k = s'(gamma_1) + s'(gamma_2)``.

    Parameters
    ----------
    mech : Mechanism
    deflections : array-like, shape (..., n_springs)
        As for :func:`joint_torque`.

    Returns
    -------
    k : ndarray, shape (..., p)
        Joint stiffnesses in the order of ``mech.actuated``, the ``k`` of :func:`cartesian_stiffness`.

    Examples
    --------
    A VIA whose springs co-contract equally holds no torque but is stiffer than at rest:

    >>> import numpy as np
    >>> import vsmlab
    >>> from vsmlab.analysis import joint_stiffness, joint_torque
    >>> mech = vsmlab.design("R^2RR+R^RR")
    >>> gamma = np.array([0.5, 0.5, 0.0])  # leg1.base.1, leg1.base.2, leg2.base
    >>> print(joint_torque(mech, gamma), np.round(joint_stiffness(mech, gamma), 4))
    [0. 0.] [10.2758  5.    ]
    """
    return _per_joint(mech, deflections, "stiffness")


def spring_energy(mech: Mechanism, deflections):
    """Total energy stored in the springs, ``U = sum_j U_j(gamma_j)``.

    Parameters
    ----------
    mech : Mechanism
        Whose springs, in the order of ``mech.spring_labels``.
    deflections : array-like, shape (..., n_springs)
        One deflection (rad) per spring.

    Returns
    -------
    U : ndarray, shape (...)
        Each ``U_j`` is the spring's :meth:`~vsmlab.model.SpringLaw.energy`.
    """
    g = np.asarray(deflections, dtype=float)
    total = 0.0
    for _, joint, cols in _split(mech, g):
        total = total + np.sum(joint.spring.energy(cols), axis=-1)
    return total


def quadratic_form(v, M, w=None):
    """``v^T M w`` over leading batch axes, summed in one fixed order.

    A three-operand ``numpy.einsum("ri,rij,rj->r", ...)`` sums its terms in an order that depends on the batch's
    shape, so a pose's value in a batch could differ in the last bits from its value alone; here every term is
    an element-wise product, added in the order of ``(i, j)``.

    Parameters
    ----------
    v : array-like, shape (..., m)
    M : array-like, shape (..., m, m)
        Broadcast against ``v`` and ``w`` on the leading axes (e.g. ``(R, q, m, m)`` with ``v`` of shape
        ``(R, 1, m)``).
    w : array-like, shape (..., m), optional
        Default ``v``.

    Returns
    -------
    ndarray, shape (...)
    """
    v = np.asarray(v, dtype=float)
    M = np.asarray(M, dtype=float)
    w = v if w is None else np.asarray(w, dtype=float)
    m = M.shape[-1]
    out = None
    for i in range(m):
        for j in range(m):
            term = v[..., i] * M[..., i, j] * w[..., j]
            out = term if out is None else out + term
    return out

