r"""Preload spaces and particular solutions of the joint torques (SPEC section 5).

Joint torques that balance an external end-effector force ``f`` (``f = A^T tau``) are

.. math:: \tau = A^{+T} f + N u, \qquad A^{+T} = A (A^T A)^{-1},

with ``u`` in ``R^(p-2)``.  ``N`` is a basis of the preload space:

* ``consistent`` (default): ``ker(A^T)``, self-equilibrated: ``A^T N u = 0``, the preload leaves no net
  force on the end-effector;
* ``paper``: ``ker(J)`` of the constraint Jacobian ``J = -J_x^+ J_q``, as the paper writes it.  In general
  ``A^T N u != 0``: this preload leaves a net force, which :func:`net_force` reports.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._constants import PRELOAD_SPACES
from ..errors import InputError, OptionError
from ._kinematics import Configuration, constraint_jacobian, inverse_2x2

__all__ = ["PRELOAD_SPACES", "PreloadSpace", "preload_space", "null_space", "particular_torque", "net_force",
           "as_load"]

# PRELOAD_SPACES, the preload spaces by name (consistent, paper), is defined in vsmlab._constants.


def as_load(load, dofs: int = 2) -> np.ndarray:
    """Validate an end-effector load: ``None`` (zero) or ``dofs`` finite numbers.

    Parameters
    ----------
    load : array-like, shape (dofs,), or None
        External force ``(fx, fy)`` on the end-effector (a platform: ``(fx, fy, mz)``, the moment last);
        None means no load.
    dofs : int, optional
        Degrees of freedom of the end-effector: 2 (default) or 3.  A 2-DOF load given to a 3-DOF mechanism
        means no moment.

    Returns
    -------
    ndarray, shape (dofs,)
        The load as floats (zeros for None).

    Raises
    ------
    InputError
        If ``load`` is neither None nor that many finite numbers.
    """
    what = "two numbers (fx, fy)" if dofs == 2 else "two or three numbers (fx, fy[, mz])"
    if load is None:
        return np.zeros(dofs)
    try:
        f = np.asarray(load, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise InputError(f"load {load!r} must be {what}") from None
    if dofs == 3 and f.shape == (2,):
        f = np.append(f, 0.0)
    if f.shape != (dofs,) or not np.all(np.isfinite(f)):
        raise InputError(f"load {load!r} must be {what.replace('numbers', 'finite numbers')}")
    return f


def _inverse_gram(G):
    """Inverses of small symmetric Gram matrices (N, m, m); NaN (no warning) where singular."""
    if G.shape[-1] == 2:
        return inverse_2x2(G)
    out = np.full(G.shape, np.nan)
    det = np.linalg.det(G) if G.size else np.zeros(G.shape[:1])
    scale = np.einsum("nii->n", G) ** G.shape[-1]
    ok = np.isfinite(det) & (np.abs(det) > 1e-14 * scale)  # det relative to trace^m: rank-deficient below
    if np.any(ok):
        out[ok] = np.linalg.inv(G[ok])
    return out


def null_space(M):
    """Orthonormal bases of the null spaces of full-rank ``m x p`` matrices (``m`` = 2 or 3).

    Parameters
    ----------
    M : array-like, shape (N, m, p)
        Full-rank matrices (``A^T`` or the constraint Jacobian), ``p >= m``.

    Returns
    -------
    basis : ndarray, shape (N, p, p - m)
        Orthonormal columns with ``M @ basis = 0``.  For ``p = m`` it is empty; for ``m = 2, p = 3`` the closed form
        ``m_1 x m_2 / |m_1 x m_2|`` is used; otherwise Gram-Schmidt with pivoting on the projector onto
        ``ker(M)``.  The sign (and for ``p > 3`` the choice) of the basis is arbitrary but deterministic.
        Where ``M`` is rank-deficient or not finite (singular or unreachable poses, whose ``A`` holds ``inf``
        or NaN) the columns are NaN; those poses are left out of the arithmetic, so no floating-point warning
        arises, and the other poses get exactly what they would get alone.
    """
    M = np.asarray(M, dtype=float)
    N, m, p = M.shape
    if p == m:
        return np.zeros((N, p, 0))
    basis = np.full((N, p, p - m), np.nan)
    rows = np.flatnonzero(np.all(np.isfinite(M), axis=(1, 2)))
    Mv = M[rows]
    if p == 3 and m == 2:
        n = np.cross(Mv[:, 0, :], Mv[:, 1, :])
        norm = np.linalg.norm(n, axis=-1, keepdims=True)
        full = norm[:, 0] > 0  # m_1 x m_2 = 0: rank-deficient
        basis[rows[full], :, 0] = n[full] / norm[full]
        return basis
    # Gram-Schmidt with pivoting on the columns of the projector P = I - M^T (M M^T)^-1 M onto ker(M):
    # elementwise over the batch, much faster than a batched SVD of small matrices.
    G = _inverse_gram(Mv @ np.swapaxes(Mv, -1, -2))
    full = np.all(np.isfinite(G), axis=(1, 2))  # det(M M^T) = 0: rank-deficient
    rows, Mv, G = rows[full], Mv[full], G[full]
    P = np.eye(p)[None] - np.swapaxes(Mv, -1, -2) @ (G @ Mv)
    cols = np.swapaxes(P, -1, -2).copy()  # (n, p candidates, p)
    out = np.empty((rows.size, p, p - m))
    at = np.arange(rows.size)
    for k in range(p - m):
        norms = np.linalg.norm(cols, axis=-1)
        best = np.argmax(norms, axis=1)
        v = cols[at, best] / norms[at, best][:, None]
        out[:, :, k] = v
        cols -= np.einsum("ncp,np->nc", cols, v)[..., None] * v[:, None, :]
    basis[rows] = out
    return basis


def particular_torque(A, load):
    """Minimum-norm torques ``A^+T f = A (A^T A)^-1 f`` that balance the load.

    Parameters
    ----------
    A : array-like, shape (N, p, m)
        ``d q_a / d x``.
    load : array-like, shape (m,) or (N, m)
        End-effector force ``f``, one for all poses or one per pose.

    Returns
    -------
    tau : ndarray, shape (N, p)
        The torques of least norm with ``A^T tau = f``; zeros when the load is zero; NaN (and no warning)
        where ``A`` is not finite or ``A^T A`` is singular.
    """
    A = np.asarray(A, dtype=float)
    f = np.broadcast_to(np.asarray(load, dtype=float), A.shape[:1] + A.shape[2:])
    if not np.any(f):
        return np.zeros(A.shape[:2])
    # poses whose A is not finite or A^T A singular (singular or unreachable poses) get NaN, computed apart so
    # that no floating-point warning arises; the others get exactly what they would get alone
    tau = np.full(A.shape[:2], np.nan)
    rows = np.flatnonzero(np.all(np.isfinite(A), axis=(1, 2)))
    G = _inverse_gram(np.einsum("npi,npj->nij", A[rows], A[rows]))
    full = np.all(np.isfinite(G), axis=(1, 2))
    rows, G = rows[full], G[full]
    tau[rows] = np.einsum("npi,nij,nj->np", A[rows], G, f[rows])
    return tau


def net_force(A, tau):
    """End-effector force ``A^T tau`` that joint torques exert.

    Parameters
    ----------
    A : array-like, shape (N, p, m)
        The inverse-kinematics Jacobian ``d q_a / d x`` (rows: actuated coordinates).
    tau : array-like, shape (N, ..., p)
        Joint torques; middle axes (e.g. candidates per pose) broadcast.

    Returns
    -------
    ndarray, shape (N, ..., m)
        ``A^T tau``: zero for a self-equilibrated preload.

    Examples
    --------
    The ``paper`` preload leaves a net force where the ``consistent`` one leaves none:

    >>> import numpy as np
    >>> import vsmlab
    >>> from vsmlab.analysis import net_force, preload_space
    >>> cfg = vsmlab.configure(vsmlab.design("3R^RR"), [[0.2, 0.1]], (1, 1, 1))
    >>> for kind in ("consistent", "paper"):
    ...     space = preload_space(cfg, kind)
    ...     print(kind, np.round(np.abs(net_force(cfg.A, space.torques([[1.0]]))), 4))
    consistent [[0. 0.]]
    paper [[0.6894 0.9231]]
    """
    A = np.asarray(A, dtype=float)
    tau = np.asarray(tau, dtype=float)
    A = A.reshape(A.shape[:1] + (1,) * (tau.ndim - 2) + A.shape[1:])
    return np.einsum("...pi,...p->...i", A, tau)


@dataclass(frozen=True)
class PreloadSpace:
    """The torques ``tau = tau_0 + N u`` available at each pose.

    Attributes
    ----------
    kind : str
        ``"consistent"`` or ``"paper"``.
    basis : ndarray, shape (N, p, d)
        Orthonormal basis ``N`` of the preload space, ``d = p - m`` (``m`` = 2, or 3 with a platform).
    particular : ndarray, shape (N, p)
        ``tau_0 = A^+T f``.
    load : ndarray, shape (m,)
        The external force ``f`` that ``tau_0`` balances.
    """

    kind: str
    basis: np.ndarray
    particular: np.ndarray
    load: np.ndarray

    @property
    def dim(self) -> int:
        """Dimension ``d = p - m`` of the preload space."""
        return int(self.basis.shape[-1])

    def torques(self, u):
        """Torques ``tau_0 + N u`` for preload coordinates ``u``.

        Parameters
        ----------
        u : array-like, shape (N, ..., d)
            Preload coordinates per pose; middle axes (candidates) broadcast.

        Returns
        -------
        ndarray, shape (N, ..., p)
        """
        u = np.asarray(u, dtype=float)
        b = self.basis.reshape(self.basis.shape[:1] + (1,) * (u.ndim - 2) + self.basis.shape[1:])
        t0 = self.particular.reshape(self.particular.shape[:1] + (1,) * (u.ndim - 2) + self.particular.shape[1:])
        return t0 + np.einsum("...pd,...d->...p", b, u)


def preload_space(config: Configuration, kind: str = "consistent", load=None) -> PreloadSpace:
    """The preload space of SPEC section 5 at every pose of a configuration.

    Parameters
    ----------
    config : Configuration
        Poses with inverse kinematics solved (valid poses; singular ones give NaN bases).
    kind : {"consistent", "paper"}, optional
        ``consistent`` (default): ``N`` spans ``ker(A^T)``, self-equilibrated.  ``paper``: ``N`` spans
        ``ker(J)`` of the constraint Jacobian (:func:`~vsmlab.analysis.constraint_jacobian`).
    load : array-like, shape (m,), optional
        External force on the end-effector that the springs balance (default zero); a platform (``m = 3``)
        takes ``(fx, fy)`` or ``(fx, fy, mz)``.

    Returns
    -------
    PreloadSpace
        Basis ``N`` (shape (N, p, p - m)) and particular torques ``A^+T f`` (shape (N, p)).

    Raises
    ------
    OptionError
        For an unknown ``kind``.
    InputError
        If ``load`` is neither None nor two finite numbers ``(fx, fy)``.

    See Also
    --------
    net_force : The force a preload leaves on the end-effector.
    vsmlab.stiffness_range : Optimises the stiffness over this space.
    """
    if kind not in PRELOAD_SPACES:
        raise OptionError(f"unknown preload space {kind!r}; allowed: {', '.join(PRELOAD_SPACES)}")
    A = config.A
    f = as_load(load, A.shape[-1])
    M = np.swapaxes(A, -1, -2) if kind == "consistent" else constraint_jacobian(config)
    return PreloadSpace(kind, null_space(M), particular_torque(A, f), f)
