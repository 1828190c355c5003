"""Batched kinematics of planar parallel mechanisms: inverse kinematics, Jacobians, condition index, Hessians.

Leg inverse/forward kinematics, leg Jacobians, ``A = d q_a / d x``, the constraint Jacobian, the condition
index and the Hessians of the actuated coordinates (SPEC sections 2, 3 and 12).

Every function is batch-first: poses have shape ``(..., m)`` (or ``(N, m)`` in a :class:`Configuration`),
``m = 2`` for a point end-effector ``(x, y)`` and ``m = 3`` for a platform ``(x, y, phi)``, and no function
loops over poses in Python.  Loops over legs or actuated coordinates (a handful) are fine.

Conventions for leg ``i`` with base ``B``, links ``r`` and ``l``, reaching its end point ``P_i``::

    P_i = B + r (cos theta, sin theta) + l (cos(theta + phi), sin(theta + phi))

``P_i = x`` for a point end-effector and ``P_i = (x, y) + R(phi_p) p_i`` for a platform at orientation
``phi_p`` with attachment point ``p_i``.  Elbow solution 1 has ``phi in [0, pi]``, solution 2
``phi in [-pi, 0]``.  A point end-effector is the case ``m = 2`` of the same code: ``dP_i / dX = I``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import ClassVar

import numpy as np

from ..errors import EmptyWorkspaceError, InputError, SingularPoseError, UnreachablePoseError
from ..model import Mechanism, parse_solution

__all__ = [
    "CONDITION_CUTOFF",
    "Configuration",
    "configure",
    "leg_inverse_kinematics",
    "leg_forward_kinematics",
    "leg_jacobian",
    "inverse_2x2",
    "condition_index",
    "constraint_jacobian",
    "actuated_hessians",
    "as_poses",
    "disjoint_legs",
    "leg_ends",
    "inverse_3x3",
]

#: The paper's singularity filter: poses with ``1 / cond_2(A^T A)`` below this are discarded (SPEC section 3).
CONDITION_CUTOFF = 1e-4
#: Reachability slack: ``|cos phi| <= 1 + REACH_TOL`` counts as reachable.  Grid points on the boundary
#: circles ``|x - B| = r + l`` or ``|r - l|`` give ``|cos phi| = 1`` up to a few ulps (~1e-16); 1e-12 keeps
#: them, while any pose really outside is off by far more.
REACH_TOL = 1e-12


def as_poses(x, dof: int = 2) -> np.ndarray:
    """Validate poses: a float array of shape ``(..., m)`` with finite entries.

    Parameters
    ----------
    x : array-like, shape (..., m)
        End-effector positions ``(x, y)`` (``m = 2``) or platform poses ``(x, y, phi)`` (``m = 3``, ``phi`` in
        radians).
    dof : {2, 3}, optional
        ``m``, the degrees of freedom of the end-effector (default 2; :attr:`Mechanism.dof`).

    Returns
    -------
    ndarray, shape (..., m)
        ``x`` as a float array (not copied if it already is one).

    Raises
    ------
    InputError
        If ``x`` is not numeric, the last axis is not ``m``, or an entry is NaN or infinite.
    """
    what = "(..., 2): (x, y)" if dof == 2 else "(..., 3): (x, y, phi) with phi in radians"
    try:
        x = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"poses must be numbers of shape {what}, got {x!r}") from None
    if x.ndim == 0 or x.shape[-1] != dof:
        raise InputError(f"poses must have shape {what}, got shape {x.shape}")
    if not np.all(np.isfinite(x)):
        raise InputError("poses contain NaN or infinite values; every coordinate must be finite")
    return x


def disjoint_legs(mechanism: Mechanism):
    """Why no pose can be reached by every leg, judged pair by pair, or None.

    Leg ``i`` reaches the annulus ``a_i <= |x - B_i| <= b_i`` (``a_i = |r_i - l_i|``, ``b_i = r_i + l_i``).
    Two annuli with centres ``d`` apart meet iff ``d <= b_i + b_j`` and ``d >= a_i - b_j`` and
    ``d >= a_j - b_i``.  A pair that fails makes the workspace of every kinematic solution empty
    (a sufficient test: three or more legs can miss a common point although every pair meets).

    With a platform, leg ``i`` holds its attachment point ``P_i = c + R(phi) p_i`` in that annulus, so at some
    orientation the centre ``c`` reaches exactly the annulus widened by ``|p_i|`` on both sides:
    ``max(0, a_i - |p_i|) <= |c - B_i| <= b_i + |p_i|``.  The pair test runs on those (it ignores that the
    legs share one orientation, so it never refuses a mechanism with a pose).

    Parameters
    ----------
    mechanism : Mechanism
        Any mechanism.

    Returns
    -------
    str or None
        A sentence naming the first pair of legs that can never meet and by how much, else None.

    Examples
    --------
    >>> import vsmlab
    >>> from vsmlab.analysis import disjoint_legs
    >>> disjoint_legs(vsmlab.design("2R^R^R")) is None
    True
    >>> print(disjoint_legs(vsmlab.design("2R^R^R", r=0.2, l=0.2)))  # doctest: +NORMALIZE_WHITESPACE
    legs 1 and 2 can never meet: their bases are 1 apart, but together they reach at most r+l of both = 0.8
    (0.2 short)
    """
    bases, r, l = mechanism.bases, mechanism.r, mechanism.l
    a, b = np.abs(r - l), r + l
    platform = mechanism.platform is not None
    if platform:  # the centre's annulus at some orientation: widened by the attachment's distance
        offset = np.hypot(*np.asarray(mechanism.platform.points, dtype=float).T)
        a, b = np.maximum(a - offset, 0.0), b + offset
    reach = "r+l+|p| of both" if platform else "r+l of both"
    inner = "|r-l|-|p|" if platform else "|r-l|"
    whom = "the platform's centre through leg" if platform else "leg"
    n = mechanism.n_legs
    for i in range(n):
        for j in range(i + 1, n):
            d = float(np.hypot(*(bases[i] - bases[j])))
            if d > b[i] + b[j]:
                return (f"legs {i + 1} and {j + 1} can never meet: their bases are {d:.6g} apart, but together "
                        f"they reach at most {reach} = {b[i] + b[j]:.6g} ({d - b[i] - b[j]:.3g} short)")
            for k, m in ((i, j), (j, i)):
                if d < a[k] - b[m]:
                    return (f"legs {i + 1} and {j + 1} can never meet: {whom} {m + 1} reaches at most "
                            f"{b[m]:.6g} from its base, {d:.6g} from the base of leg {k + 1}, through which it "
                            f"cannot come closer than {inner} = {a[k]:.6g} to that base")
    return None


def leg_inverse_kinematics(base, r, l, x, elbow):
    """Inverse kinematics of 2R legs.

    With ``d = x - B`` and ``c = (|d|^2 - r^2 - l^2) / (2 r l)``, ``phi = +-arccos(c)`` (``+`` for elbow 1) and
    ``theta = atan2(d_y, d_x) - atan2(l sin phi, r + l cos phi)``.

    Parameters
    ----------
    base : array-like, shape (..., 2)
        Base points ``B``.
    r, l : array-like, shape (...)
        Link lengths.
    x : array-like, shape (..., 2)
        End-effector positions (broadcast against ``base``).
    elbow : array-like of int, shape (...)
        Elbow solution, 1 (``sin phi >= 0``) or 2 (``sin phi <= 0``).

    Returns
    -------
    theta, phi : ndarray, shape (...)
        Joint angles (rad): ``theta`` absolute, ``phi`` relative to the proximal link, in ``[-pi, pi]``;
        NaN where the leg cannot reach.
    reachable : ndarray of bool, shape (...)
        ``|r - l| <= |x - B| <= r + l`` (with a slack of :data:`REACH_TOL` on ``|cos phi|``).

    See Also
    --------
    leg_forward_kinematics : The inverse map.

    Examples
    --------
    >>> import numpy as np
    >>> from vsmlab.analysis import leg_inverse_kinematics
    >>> theta, phi, ok = leg_inverse_kinematics((0.0, 0.0), 0.5, 0.5, [[0.5, 0.5], [2.0, 0.0]], 1)
    >>> print(np.round(theta, 4), np.round(phi, 4), ok)
    [ 0. nan] [1.5708    nan] [ True False]
    """
    base = np.asarray(base, dtype=float)
    x = np.asarray(x, dtype=float)
    r = np.asarray(r, dtype=float)
    l = np.asarray(l, dtype=float)
    d = x - base
    rho2 = d[..., 0] ** 2 + d[..., 1] ** 2
    c = (rho2 - r * r - l * l) / (2.0 * r * l)
    reachable = np.abs(c) <= 1.0 + REACH_TOL
    sign = np.where(np.asarray(elbow) == 1, 1.0, -1.0)
    phi = sign * np.arccos(np.clip(c, -1.0, 1.0))
    theta = np.arctan2(d[..., 1], d[..., 0]) - np.arctan2(l * np.sin(phi), r + l * np.cos(phi))
    theta = np.where(reachable, theta, np.nan)
    phi = np.where(reachable, phi, np.nan)
    return theta, phi, reachable


def leg_forward_kinematics(base, r, l, theta, phi):
    """Forward kinematics of 2R legs.

    Parameters
    ----------
    base : array-like, shape (..., 2)
        Base points ``B``.
    r, l : array-like, shape (...)
        Proximal and distal link lengths.
    theta, phi : array-like, shape (...)
        Absolute proximal angle and relative elbow angle (rad).

    Returns
    -------
    x : ndarray, shape (..., 2)
        End-effector positions ``E + l (cos(theta + phi), sin(theta + phi))``.
    elbow : ndarray, shape (..., 2)
        Elbow positions ``E = B + r (cos theta, sin theta)``.
    """
    base = np.asarray(base, dtype=float)
    theta = np.asarray(theta, dtype=float)
    phi = np.asarray(phi, dtype=float)
    r = np.asarray(r, dtype=float)
    l = np.asarray(l, dtype=float)
    elbow = base + np.stack([r * np.cos(theta), r * np.sin(theta)], axis=-1)
    x = elbow + np.stack([l * np.cos(theta + phi), l * np.sin(theta + phi)], axis=-1)
    return x, elbow


def leg_jacobian(r, l, theta, phi):
    r"""Leg Jacobians ``J = d x / d(theta, phi)``, ``det J = r l sin(phi)``.

    .. math::

        J = \begin{pmatrix} -r \sin\theta - l \sin(\theta + \phi) & -l \sin(\theta + \phi) \\
                             r \cos\theta + l \cos(\theta + \phi) &  l \cos(\theta + \phi) \end{pmatrix}

    Parameters
    ----------
    r, l : array-like, shape (...)
        Proximal and distal link lengths.
    theta, phi : array-like, shape (...)
        Joint angles (rad).

    Returns
    -------
    J : ndarray, shape (..., 2, 2)
        Column 0 is ``d x / d theta``, column 1 is ``d x / d phi``.
    """
    theta = np.asarray(theta, dtype=float)
    phi = np.asarray(phi, dtype=float)
    r = np.asarray(r, dtype=float)
    l = np.asarray(l, dtype=float)
    tp = theta + phi
    ls, lc = l * np.sin(tp), l * np.cos(tp)
    J = np.empty(np.broadcast(theta, r).shape + (2, 2))
    J[..., 0, 0] = -r * np.sin(theta) - ls
    J[..., 1, 0] = r * np.cos(theta) + lc
    J[..., 0, 1] = -ls
    J[..., 1, 1] = lc
    return J


def inverse_2x2(M):
    """Closed-form inverses of 2x2 matrices; ``inf``/``nan`` where singular (no warning).

    Parameters
    ----------
    M : array-like, shape (..., 2, 2)
        Matrices.

    Returns
    -------
    ndarray, shape (..., 2, 2)
        ``adj(M) / det M``; non-finite where ``det M = 0`` (or where ``M`` has NaN entries).
    """
    M = np.asarray(M, dtype=float)
    det = M[..., 0, 0] * M[..., 1, 1] - M[..., 0, 1] * M[..., 1, 0]
    out = np.empty_like(M)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / det
        out[..., 0, 0] = M[..., 1, 1] * inv
        out[..., 1, 1] = M[..., 0, 0] * inv
        out[..., 0, 1] = -M[..., 0, 1] * inv
        out[..., 1, 0] = -M[..., 1, 0] * inv
    return out


def inverse_3x3(M):
    """Closed-form inverses of 3x3 matrices (adjugate over determinant); ``inf``/``nan`` where singular.

    Parameters
    ----------
    M : array-like, shape (..., 3, 3)

    Returns
    -------
    ndarray, shape (..., 3, 3)
        Non-finite where ``det M = 0`` or ``M`` has non-finite entries (no warning).
    """
    M = np.asarray(M, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        c0 = np.cross(M[..., 1, :], M[..., 2, :])
        c1 = np.cross(M[..., 2, :], M[..., 0, :])
        c2 = np.cross(M[..., 0, :], M[..., 1, :])
        det = np.sum(M[..., 0, :] * c0, axis=-1)
        return np.stack([c0, c1, c2], axis=-1) / det[..., None, None]


def _inverse_small(M):
    """Inverses of 2x2 or 3x3 matrices (:func:`inverse_2x2`, :func:`inverse_3x3`), by the size of ``M``."""
    return inverse_2x2(M) if np.shape(M)[-1] == 2 else inverse_3x3(M)


def leg_ends(mechanism: Mechanism, x):
    r"""Where each leg's distal end must be: the end-effector, or its attachment point on the platform.

    For a platform at pose ``X = (x, y, phi)``, leg ``i`` ends at
    ``P_i = (x, y) + v_i``, ``v_i = R(phi) p_i``; for a point end-effector ``P_i = x``.

    Parameters
    ----------
    mechanism : Mechanism
    x : ndarray, shape (N, m)
        Validated poses (:func:`as_poses` with ``m = mechanism.dof``).

    Returns
    -------
    ends : ndarray, shape (N, n, 2), or (N, 1, 2) for a point end-effector
        ``P_i``; a point end-effector gives ``x[:, None, :]`` (a view, broadcast over the legs).
    offsets : ndarray, shape (N, n, 2), or None for a point end-effector
        ``v_i = R(phi) p_i``; ``dP_i / d phi = (-v_iy, v_ix)`` and ``d^2 P_i / d phi^2 = -v_i``.
    """
    if mechanism.platform is None:
        return x[:, None, :], None
    p = mechanism.platform.points  # (n, 2)
    c, s = np.cos(x[:, 2])[:, None], np.sin(x[:, 2])[:, None]
    v = np.stack([c * p[:, 0] - s * p[:, 1], s * p[:, 0] + c * p[:, 1]], axis=-1)  # (N, n, 2)
    return x[:, None, :2] + v, v


def _end_jacobian(offsets):
    """``G_i = dP_i / dX = [[1, 0, -v_y], [0, 1, v_x]]``, shape (N, n, 2, 3), from the offsets ``v_i``."""
    G = np.zeros(offsets.shape[:-1] + (2, 3))
    G[..., 0, 0] = G[..., 1, 1] = 1.0
    G[..., 0, 2] = -offsets[..., 1]
    G[..., 1, 2] = offsets[..., 0]
    return G


def condition_index(A, length: float = 1.0):
    r"""Condition index ``c = 1 / cond_2(A'^T A') = lambda_min / lambda_max`` (SPEC sections 3 and 12).

    For a point end-effector ``A' = A`` and the eigenvalues of the symmetric 2x2 matrix ``A^T A`` are
    closed-form, so

    .. math:: c = \frac{\lambda_{\min}}{\lambda_{\max}} = \frac{\det(A^T A)}{\lambda_{\max}^2}.

    For a platform (``m = 3``) ``A' = A diag(1, 1, 1/L)`` with the characteristic length ``L``, so that the
    orientation column (joint angle per radian) is commensurate with the positions (per unit length).

    Parameters
    ----------
    A : array-like, shape (..., p, m)
        ``d q_a / d x`` at each pose, ``m`` = 2 or 3.
    length : float, optional
        The characteristic length ``L`` of a platform (default 1; not used for ``m = 2``).

    Returns
    -------
    c : ndarray, shape (...)
        In ``[0, 1]``; 0 where ``A`` is not finite (a singular leg) or rank-deficient.
    """
    A = np.asarray(A, dtype=float)
    if A.shape[-1] == 3:
        return _condition_index_3(A, float(length))
    with np.errstate(invalid="ignore", over="ignore"):
        # entries of the symmetric 2x2 matrix A^T A = [[a, b], [b, d]]
        a, b, d = _gram_2(A)
        half_tr = 0.5 * (a + d)
        disc = np.sqrt(np.maximum(0.25 * (a - d) ** 2 + b * b, 0.0))
        lmax = half_tr + disc
        det = a * d - b * b
        c = np.where(lmax > 0, np.maximum(det, 0.0) / (lmax * lmax), 0.0)
    return np.where(np.isfinite(c), np.clip(c, 0.0, 1.0), 0.0)


def _gram_2(A):
    """``sum_p A_p0^2``, ``sum_p A_p0 A_p1`` and ``sum_p A_p1^2`` of ``A`` (..., p, 2), as ``np.sum`` over the
    short axis gives them.

    For fewer than 8 rows NumPy's sum over a short last axis adds from the first to the last (checked for
    p = 2 .. 6 and batches of 1 to 20,000 poses in tests/analysis/test_kinematics_sums.py), which the
    running sums here repeat on whole columns, without a reduction per pose; from 8 rows on (pairwise
    summation) np.sum itself is used.
    """
    p = A.shape[-2]
    if p >= 8 or A.ndim < 2:
        return (np.sum(A[..., 0] ** 2, axis=-1), np.sum(A[..., 0] * A[..., 1], axis=-1),
                np.sum(A[..., 1] ** 2, axis=-1))
    x, y = A[..., 0, 0], A[..., 0, 1]
    a, b, d = x ** 2, x * y, y ** 2
    for i in range(1, p):
        x, y = A[..., i, 0], A[..., i, 1]
        a = a + x ** 2
        b = b + x * y
        d = d + y ** 2
    return a, b, d


def _condition_index_3(A, length):
    """:func:`condition_index` for ``m = 3``: eigenvalues of ``A'^T A'`` at the poses where ``A`` is finite."""
    scaled = A * np.array([1.0, 1.0, 1.0 / length])
    c = np.zeros(A.shape[:-2])
    ok = np.all(np.isfinite(scaled), axis=(-2, -1))
    if np.any(ok):
        S = scaled[ok]
        w = np.linalg.eigvalsh(np.einsum("...pi,...pj->...ij", S, S))
        with np.errstate(invalid="ignore", divide="ignore"):
            c[ok] = np.where(w[..., -1] > 0, np.maximum(w[..., 0], 0.0) / w[..., -1], 0.0)
    return np.where(np.isfinite(c), np.clip(c, 0.0, 1.0), 0.0)


@dataclass(frozen=True)
class Configuration:
    """A mechanism solved at a batch of poses: inverse kinematics and Jacobians, computed once.

    Attributes
    ----------
    mechanism : Mechanism
    solution : tuple of int, length n
    x : ndarray, shape (N, m)
        Poses: ``(x, y)`` (``m = 2``) or, for a platform, ``(x, y, phi)`` with ``phi`` in radians (``m = 3``).
    theta, phi : ndarray, shape (N, n)
        Joint angles of every leg (NaN where a leg cannot reach).
    leg_reachable : ndarray of bool, shape (N, n)
    leg_jacobian : ndarray, shape (N, n, 2, 2)
        ``J_i = dP_i / d(theta_i, phi_i)``.
    leg_inverse : ndarray, shape (N, n, 2, 2)
        ``J_i^-1`` (non-finite where a leg is singular).
    A : ndarray, shape (N, p, m)
        ``d q_a / d x``: rows of ``J_i^-1`` (times ``G_i = dP_i / dX`` for a platform) of the actuated
        coordinates.
    condition : ndarray, shape (N,)
        Condition index; 0 where unreachable or singular.
    valid : ndarray of bool, shape (N,)
        Reachable by every leg and ``condition >= condition_cutoff``.
    condition_cutoff : float
    ends : ndarray, shape (N, n, 2), optional
        For a platform, the legs' end points ``P_i`` (:func:`leg_ends`); None for a point end-effector
        (:attr:`leg_ends` is then ``x`` for every leg).
    """

    mechanism: Mechanism
    solution: tuple
    x: np.ndarray
    theta: np.ndarray
    phi: np.ndarray
    leg_reachable: np.ndarray
    leg_jacobian: np.ndarray
    leg_inverse: np.ndarray
    A: np.ndarray
    condition: np.ndarray
    valid: np.ndarray
    condition_cutoff: float = CONDITION_CUTOFF
    ends: np.ndarray | None = None

    #: The fields with one entry per pose (leading axis N), which subset and concatenate index together.
    _PER_POSE: ClassVar[tuple] = ("x", "theta", "phi", "leg_reachable", "leg_jacobian", "leg_inverse", "A",
                                  "condition", "valid", "ends")

    @property
    def n_poses(self) -> int:
        """Number of poses ``N``."""
        return self.x.shape[0]

    @property
    def dof(self) -> int:
        """Degrees of freedom ``m`` of the poses: 2, or 3 for a platform."""
        return self.x.shape[-1]

    @property
    def position(self) -> np.ndarray:
        """The positions ``(x, y)`` of the poses, shape (N, 2) (``x`` itself for a point end-effector)."""
        return self.x if self.x.shape[-1] == 2 else self.x[:, :2]

    @property
    def leg_ends(self) -> np.ndarray:
        """Where each leg ends, ``P_i``, shape (N, n, 2): the platform's attachment points, or ``x``."""
        if self.ends is not None:
            return self.ends
        return np.broadcast_to(self.x[:, None, :], self.theta.shape + (2,))

    @property
    def reachable(self) -> np.ndarray:
        """Whether every leg reaches each pose."""
        return np.all(self.leg_reachable, axis=1)

    @property
    def joint_angles(self) -> np.ndarray:
        """All joint coordinates ``(theta_i, phi_i)``."""
        return np.stack([self.theta, self.phi], axis=-1)

    @property
    def q_actuated(self) -> np.ndarray:
        """The actuated coordinates ``q_a``, in the order of ``mechanism.actuated``."""
        q = self.joint_angles
        return np.stack([q[:, c.leg, c.joint_index] for c in self.mechanism.actuated], axis=-1)

    def subset(self, mask) -> "Configuration":
        """The configuration restricted to some of its poses.

        Parameters
        ----------
        mask : array-like of bool, shape (N,), or array-like of int
            A boolean mask or an index array over the poses.

        Returns
        -------
        Configuration
            Same mechanism, solution and cut-off; every per-pose array indexed by ``mask``.
        """
        index = np.asarray(mask)
        if index.dtype == bool and index.shape == (self.n_poses,) and index.all():
            # every pose (a workspace's configuration is all valid): the copies that the boolean index would
            # make, without its gather
            return replace(self, **{name: getattr(self, name).copy() for name in self._PER_POSE
                                    if getattr(self, name) is not None})
        return replace(self, **{name: getattr(self, name)[mask] for name in self._PER_POSE
                                if getattr(self, name) is not None})

    @staticmethod
    def concatenate(parts) -> "Configuration":
        """Several configurations of one mechanism as one batch (e.g. the workspaces of its kinematic
        solutions, to optimise them in one call: per-pose results do not depend on the batch).

        Parameters
        ----------
        parts : sequence of Configuration
            Same mechanism and cut-off; at least one.

        Returns
        -------
        Configuration
            The poses of all parts in order; ``solution`` is the first part's (the per-pose arrays hold each
            pose's own joint angles).
        """
        parts = list(parts)
        first = parts[0]
        return replace(first, **{name: np.concatenate([getattr(c, name) for c in parts], axis=0)
                                 for name in first._PER_POSE if getattr(first, name) is not None})


@dataclass(frozen=True)
class LegSolutions:
    """Both elbow solutions of every leg at a batch of poses, to share between kinematic solutions.

    Attributes
    ----------
    x : ndarray, shape (N, m)
        Poses (``m = 3`` for a platform).
    theta, phi : ndarray, shape (2, N, n)
        Index 0 is elbow solution 1, index 1 is elbow solution 2.
    reachable : ndarray of bool, shape (N, n)
    jacobian, inverse : ndarray, shape (2, N, n, 2, 2)
    """

    x: np.ndarray
    theta: np.ndarray
    phi: np.ndarray
    reachable: np.ndarray
    jacobian: np.ndarray
    inverse: np.ndarray

    def select(self, solution):
        """Joint angles, Jacobians and their inverses of one kinematic solution.

        Parameters
        ----------
        solution : sequence of int, shape (n,)
            A validated kinematic solution (entries 1 or 2).

        Returns
        -------
        theta, phi : ndarray, shape (N, n)
        jacobian, inverse : ndarray, shape (N, n, 2, 2)
        """
        pick = [int(s) - 1 for s in solution]  # which elbow of each leg
        # each leg's slice of its elbow, stacked: C-contiguous arrays (the fancy index gave transposed views)
        return tuple(np.stack([a[k, :, i] for i, k in enumerate(pick)], axis=1)
                     for a in (self.theta, self.phi, self.jacobian, self.inverse))


def solve_legs(mechanism: Mechanism, x) -> LegSolutions:
    """Inverse kinematics and leg Jacobians of both elbow solutions of every leg.

    Parameters
    ----------
    mechanism : Mechanism
        The mechanism whose legs are solved.
    x : array-like, shape (N, m)
        Poses (any shape ``(..., m)`` is flattened to ``(N, m)``; ``m = mechanism.dof``).

    Returns
    -------
    LegSolutions
        Shared by the ``2^n`` kinematic solutions (``configure(..., legs=...)``).

    Raises
    ------
    InputError
        If ``x`` is not a finite array of shape ``(..., m)``.
    """
    m = mechanism.dof
    x = as_poses(x, m).reshape(-1, m)
    bases, r, l = mechanism.bases, mechanism.r, mechanism.l
    elbow = np.array([1, 2])[:, None, None]
    ends, _ = leg_ends(mechanism, x)
    theta, phi, reach = leg_inverse_kinematics(bases[None, None], r[None, None], l[None, None],
                                               ends[None], elbow)
    J = leg_jacobian(r[None, None], l[None, None], theta, phi)
    return LegSolutions(x, theta, phi, reach[0], J, inverse_2x2(J))


def configure(mechanism: Mechanism, x, solution, *, condition_cutoff: float = CONDITION_CUTOFF,
              strict: bool = False, legs: LegSolutions | None = None) -> Configuration:
    """Solve inverse kinematics and compute the Jacobians of a mechanism at a batch of poses.

    For each leg ``i`` the leg Jacobian ``J_i = dP_i / d(theta_i, phi_i)`` is inverted in closed form; the rows
    of ``J_i^-1`` that belong to actuated coordinates make ``A = d q_a / d x`` (p x 2), and the condition
    index ``c = 1 / cond_2(A^T A)`` marks the poses kept by the paper's filter (SPEC section 3).

    For a platform (SPEC section 12) each leg reaches its attachment point ``P_i = (x, y) + R(phi) p_i``,
    ``A = d q_a / d(x, y, phi)`` (p x 3) has the rows of ``J_i^-1 G_i`` with ``G_i = dP_i / dX``, and the
    condition index uses ``A' = A diag(1, 1, 1/L)``, ``L`` = ``mechanism.characteristic_length``.

    Parameters
    ----------
    mechanism : Mechanism
        The mechanism (:func:`~vsmlab.model.design`, :class:`~vsmlab.model.Mechanism` or a file).
    x : array-like, shape (N, m) or (m,)
        Poses; any shape ``(..., m)`` is flattened to ``(N, m)``.  ``m = 2`` for a point end-effector,
        ``m = 3`` for a platform: ``(x, y, phi)``, ``phi`` in radians.
    solution : sequence of int or str, length n
        Kinematic solution ``(s_1, ..., s_n)``, each 1 (``sin phi_i >= 0``) or 2; or ``"1,2,1"``.
    condition_cutoff : float, optional
        Threshold of the singularity filter in ``[0, 1)`` (default :data:`CONDITION_CUTOFF`, 1e-4).
    strict : bool, optional
        Raise instead of masking when a pose is unreachable or singular (default False).

    Returns
    -------
    Configuration
        Joint angles, Jacobians, ``A`` (shape (N, p, m)), condition index and the ``valid`` mask.  Poses
        that a leg cannot reach have NaN angles and condition 0.

    Other Parameters
    ----------------
    legs : LegSolutions, optional
        Both elbow solutions at the same poses (:func:`solve_legs`), so that the inverse kinematics of the
        2^n kinematic solutions is solved once; ``x`` must be ``legs.x``.

    Raises
    ------
    SolutionError
        If ``solution`` does not have ``n`` entries of 1 or 2.
    InputError
        If ``x`` is not a finite array of shape ``(..., m)``, ``condition_cutoff`` is not in ``[0, 1)``, or
        ``legs`` were solved at other poses.
    UnreachablePoseError
        With ``strict``, naming the first leg that cannot reach and by how much.
    SingularPoseError
        With ``strict``, when the condition index is below the cut-off.
    EmptyWorkspaceError
        With ``strict``, when two legs can never meet (:func:`disjoint_legs`), whatever the pose.

    See Also
    --------
    vsmlab.cartesian_stiffness : ``K_x = A^T K_q A`` from ``Configuration.A``.
    vsmlab.stiffness_range : The extreme stiffnesses at these poses.
    vsmlab.workspace : The poses of a grid that pass the filter.

    Examples
    --------
    >>> import numpy as np
    >>> import vsmlab
    >>> mech = vsmlab.design("3R^RR")
    >>> cfg = vsmlab.configure(mech, [[0.0, 0.0], [0.2, 0.1], [2.0, 0.0]], (1, 1, 1))
    >>> cfg.A.shape
    (3, 3, 2)
    >>> cfg.valid
    array([ True,  True, False])
    >>> print(np.round(cfg.condition, 4))  # isotropic at the centre; (2, 0) is out of reach
    [1.     0.0375 0.    ]
    >>> vsmlab.configure(mech, [2.0, 0.0], (1, 1, 1), strict=True)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    vsmlab.errors.UnreachablePoseError: pose (2, 0) is outside the workspace: ...

    A platform: poses ``(x, y, phi)``, a 3-column ``A``.

    >>> plat = vsmlab.design("4R^RR", platform=0.1)
    >>> cfg = vsmlab.configure(plat, [[0.0, 0.0, 0.0], [0.05, 0.0, np.radians(20)]], (1, 1, 1, 1))
    >>> cfg.A.shape, cfg.valid
    ((2, 4, 3), array([ True,  True]))
    """
    sol = parse_solution(solution, mechanism.n_legs)
    m = mechanism.dof
    x = as_poses(x, m).reshape(-1, m)
    if legs is not None and legs.x.shape != x.shape:
        raise InputError("configure: legs were solved at other poses than x")
    try:
        cutoff_ok = 0.0 <= float(condition_cutoff) < 1.0  # False for NaN
    except (TypeError, ValueError):
        cutoff_ok = False
    if not cutoff_ok:
        raise InputError(f"condition_cutoff={condition_cutoff!r} must be a number in [0, 1) (default "
                         f"{CONDITION_CUTOFF:g}); the condition index lies in [0, 1]")
    bases, r, l = mechanism.bases, mechanism.r, mechanism.l
    ends, offsets = leg_ends(mechanism, x)
    if legs is None:
        elbow = np.asarray(sol)
        theta, phi, reach = leg_inverse_kinematics(bases[None], r[None], l[None], ends, elbow[None])
        J = leg_jacobian(r[None], l[None], theta, phi)
        Jinv = inverse_2x2(J)
    else:
        theta, phi, J, Jinv = legs.select(sol)
        reach = legs.reachable
    # dq_i / dX = J_i^-1 dP_i / dX; for a point end-effector dP_i / dX = I
    dq = Jinv if offsets is None else _matmul_finite(Jinv, _end_jacobian(offsets))
    A = np.stack([dq[:, c.leg, c.joint_index, :] for c in mechanism.actuated], axis=1)
    every_leg = np.all(reach, axis=1)
    cond = np.where(every_leg, condition_index(A, mechanism.characteristic_length), 0.0)
    valid = every_leg & (cond >= condition_cutoff)
    if strict:
        why = disjoint_legs(mechanism)
        if why is not None:
            raise EmptyWorkspaceError(
                f"the workspace of {mechanism.name} is empty, so no pose can be analysed: {why}; "
                "lengthen r or l, or move the bases closer")
        _raise_if_invalid(mechanism, x, ends, reach, cond, condition_cutoff)
    return Configuration(mechanism, sol, x, theta, phi, reach, J, Jinv, A, cond, valid, condition_cutoff,
                         None if offsets is None else ends)


def _matmul_finite(a, b):
    """``a @ b`` over the last two axes without floating-point warnings (singular legs give inf/NaN)."""
    with np.errstate(invalid="ignore", over="ignore"):
        return np.einsum("...ij,...jk->...ik", a, b)


def _pose_text(x) -> str:
    """A pose for messages: ``(x, y)``, or ``(x, y, phi = D deg)`` for a platform."""
    if x.shape[-1] == 2:
        return f"({x[0]:.6g}, {x[1]:.6g})"
    return f"({x[0]:.6g}, {x[1]:.6g}, phi = {np.degrees(x[2]):.6g} deg)"


def _raise_if_invalid(mechanism, x, ends, reach, cond, cutoff):
    """Raise for the first pose that a leg cannot reach or that fails the condition filter."""
    ends = np.broadcast_to(ends, reach.shape + (2,))
    for k in range(x.shape[0]):
        for i, leg in enumerate(mechanism.legs):
            if not reach[k, i]:
                dist = float(np.hypot(*(ends[k, i] - np.asarray(leg.base))))
                what = "it" if mechanism.platform is None else f"its attachment point of leg {i + 1}"
                lo, hi = abs(leg.r - leg.l), leg.r + leg.l
                by = dist - hi if dist > hi else lo - dist
                where = "too far from" if dist > hi else "too close to"
                raise UnreachablePoseError(
                    f"pose {_pose_text(x[k])} is outside the workspace: {what} is {dist:.6g} from the "
                    f"base of leg {i + 1}, {by:.3g} {where} it; leg {i + 1} reaches distances "
                    f"[{lo:.6g}, {hi:.6g}]")
        if cond[k] < cutoff:
            raise SingularPoseError(
                f"pose {_pose_text(x[k])} is singular: condition index {cond[k]:.3g} is below the "
                f"cut-off {cutoff:g}; choose a pose away from the singularity or another solution")


def constraint_jacobian(config: Configuration):
    r"""The paper's constraint Jacobian ``J = -J_x^+ J_q`` (m x p), SPEC sections 3 and 12.

    From constraints ``g(x, q_a) = 0`` with ``J_x = dg / dx`` and ``J_q = dg / dq_a``,

    .. math:: J = -J_x^+ J_q = -(J_x^T J_x)^{-1} J_x^T J_q.

    Constraints on each leg's end point ``P_i`` (``x`` itself, or the platform's attachment point): a leg
    with only its base actuated gives ``|P_i - E_i(theta_i)| - l_i = 0``; a leg with only its elbow actuated
    gives ``|P_i - B_i| - rho_i(phi_i) = 0``; a leg with both gives ``P_i - F_i = 0``.  For a platform each
    row in ``P_i`` is carried to the pose by ``G_i = dP_i / dX``.  Its kernel is the ``paper`` preload space
    (:func:`~vsmlab.analysis.preload_space`).

    Parameters
    ----------
    config : Configuration
        Poses with inverse kinematics solved (every leg reaching).

    Returns
    -------
    J : ndarray, shape (N, m, p)
        Satisfies ``J A = I``.
    """
    mech = config.mechanism
    N, p = config.n_poses, mech.p
    col = {(c.leg, c.joint_index): k for k, c in enumerate(mech.actuated)}
    ends = config.leg_ends
    G_end = None if config.ends is None else _end_jacobian(config.ends - config.x[:, None, :2])

    def to_pose(row, i):  # a constraint row in P_i, carried to X (the identity for a point end-effector)
        return row if G_end is None else np.einsum("nc,nck->nk", row, G_end[:, i])

    Jx_rows, Jq_rows = [], []
    for i, leg in enumerate(mech.legs):
        act = [j for j in (0, 1) if (i, j) in col]
        if not act:
            continue
        th, ph = config.theta[:, i], config.phi[:, i]
        xb = ends[:, i] - np.asarray(leg.base)
        if len(act) == 2:
            for m in range(2):
                jx = np.zeros((N, 2))
                jx[:, m] = 1.0
                jq = np.zeros((N, p))
                jq[:, col[(i, 0)]] = -config.leg_jacobian[:, i, m, 0]
                jq[:, col[(i, 1)]] = -config.leg_jacobian[:, i, m, 1]
                Jx_rows.append(to_pose(jx, i))
                Jq_rows.append(jq)
        elif act == [0]:
            E = np.asarray(leg.base) + leg.r * np.stack([np.cos(th), np.sin(th)], axis=-1)
            u = (ends[:, i] - E) / leg.l
            dE = leg.r * np.stack([-np.sin(th), np.cos(th)], axis=-1)
            jq = np.zeros((N, p))
            jq[:, col[(i, 0)]] = -np.sum(u * dE, axis=-1)
            Jx_rows.append(to_pose(u, i))
            Jq_rows.append(jq)
        else:
            rho = np.linalg.norm(xb, axis=-1)
            jq = np.zeros((N, p))
            jq[:, col[(i, 1)]] = leg.r * leg.l * np.sin(ph) / rho
            Jx_rows.append(to_pose(xb / rho[:, None], i))
            Jq_rows.append(jq)
    Jx = np.stack(Jx_rows, axis=1)  # (N, rows, m)
    Jq = np.stack(Jq_rows, axis=1)  # (N, rows, p)
    G = _inverse_small(np.einsum("nmi,nmj->nij", Jx, Jx))
    Jx_pinv = np.einsum("nij,nmj->nim", G, Jx)
    return -np.einsum("nim,nmp->nip", Jx_pinv, Jq)


def actuated_hessians(config: Configuration):
    r"""Hessians ``H_j = d^2 q_j / d x^2`` of the actuated coordinates as functions of the pose.

    Differentiating ``F_i(q_i(P)) = P`` twice (summation over repeated indices ``m, c, d``):

    .. math::

        \frac{\partial^2 q_k}{\partial P_a \partial P_b}
            = -(J^{-1})_{km} \frac{\partial^2 F_m}{\partial q_c \partial q_d} (J^{-1})_{ca} (J^{-1})_{db}.

    For a point end-effector ``P_i = x``.  For a platform, ``P_i(X) = (x, y) + R(phi) p_i`` and the chain rule
    gives ``d^2 q_k / dX^2 = G_i^T (d^2 q_k / dP^2) G_i - (dq_k / dP . v_i) e_3 e_3^T`` with
    ``G_i = dP_i / dX`` and ``v_i = R(phi) p_i`` (``d^2 P_i / d phi^2 = -v_i``).

    They enter the geometric stiffness term ``sum_j tau_j H_j`` (SPEC section 4).

    Parameters
    ----------
    config : Configuration
        Poses with inverse kinematics solved.

    Returns
    -------
    H : ndarray, shape (N, p, m, m)
        Symmetric in the last two axes; ``m`` = 2, or 3 for a platform.

    See Also
    --------
    cartesian_stiffness : Takes ``hessians=H`` with ``tau``.
    """
    mech = config.mechanism
    l = mech.l[None, :]
    tp = config.theta + config.phi
    distal = l[..., None] * np.stack([np.cos(tp), np.sin(tp)], axis=-1)  # (N, n, 2)
    reach = config.leg_ends - mech.bases[None]  # F - B
    T = np.empty(config.theta.shape + (2, 2, 2))  # (N, n, m, c, d)
    T[..., :, 0, 0] = -reach
    T[..., :, 0, 1] = -distal
    T[..., :, 1, 0] = -distal
    T[..., :, 1, 1] = -distal
    Jinv = config.leg_inverse
    H = -np.einsum("nikm,nimcd,nica,nidb->nikab", Jinv, T, Jinv, Jinv, optimize=True)
    if config.ends is not None:  # a platform: carry the Hessians in P_i to the pose X = (x, y, phi)
        v = config.ends - config.x[:, None, :2]  # (N, n, 2)
        G = _end_jacobian(v)
        H = np.einsum("nica,nikcd,nidb->nikab", G, H, G, optimize=True)
        H[..., 2, 2] -= np.einsum("nikc,nic->nik", Jinv, v)
    return np.stack([H[:, c.leg, c.joint_index] for c in mech.actuated], axis=1)
