"""Preload spaces and particular solutions of the joint torques (SPEC section 5).

Joint torques that balance an external end-effector force ``f`` are ``tau = A^+T f + N u``.  ``N`` is a
basis of the preload space:

* ``consistent`` (default): ``ker(A^T)``, self-equilibrated: ``A^T N u = 0``, the preload leaves no net
  force on the end-effector;
* ``paper``: ``ker(J)`` of the constraint Jacobian ``J = -J_x^+ J_q``, as the paper writes it.  In general
  ``A^T N u != 0``: this preload leaves a net force, which :func:`net_force` reports.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError, OptionError
from ._kinematics import Configuration, constraint_jacobian, inverse_2x2

__all__ = ["PRELOAD_SPACES", "PreloadSpace", "preload_space", "null_space", "particular_torque", "net_force",
           "as_load"]

PRELOAD_SPACES = ("consistent", "paper")


def as_load(load) -> np.ndarray:
    """Validate an end-effector load: ``None`` (zero) or two finite numbers; returns shape (2,)."""
    if load is None:
        return np.zeros(2)
    try:
        f = np.asarray(load, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise InputError(f"load {load!r} must be two numbers (fx, fy)") from None
    if f.shape != (2,) or not np.all(np.isfinite(f)):
        raise InputError(f"load {load!r} must be two finite numbers (fx, fy)")
    return f


def null_space(M):
    """Orthonormal bases of the null spaces of full-rank ``2 x p`` matrices.

    Parameters
    ----------
    M : array-like, shape (N, 2, p)

    Returns
    -------
    basis : ndarray, shape (N, p, p - 2)
        Orthonormal columns with ``M @ basis = 0``.  For ``p = 3`` the closed form
        ``m_1 x m_2 / |m_1 x m_2|`` is used; otherwise Gram-Schmidt with pivoting on the projector onto
        ``ker(M)``.
    """
    M = np.asarray(M, dtype=float)
    N, _, p = M.shape
    if p == 2:
        return np.zeros((N, 2, 0))
    if p == 3:
        n = np.cross(M[:, 0, :], M[:, 1, :])
        n /= np.linalg.norm(n, axis=-1, keepdims=True)
        return n[:, :, None]
    # Gram-Schmidt with pivoting on the columns of the projector P = I - M^T (M M^T)^-1 M onto ker(M):
    # elementwise over the batch, much faster than a batched SVD of small matrices.
    G = inverse_2x2(M @ np.swapaxes(M, -1, -2))
    P = np.eye(p)[None] - np.swapaxes(M, -1, -2) @ (G @ M)
    cols = np.swapaxes(P, -1, -2).copy()  # (N, p candidates, p)
    basis = np.empty((N, p, p - 2))
    rows = np.arange(N)
    for k in range(p - 2):
        norms = np.linalg.norm(cols, axis=-1)
        best = np.argmax(norms, axis=1)
        v = cols[rows, best] / norms[rows, best][:, None]
        basis[:, :, k] = v
        cols -= np.einsum("ncp,np->nc", cols, v)[..., None] * v[:, None, :]
    return basis


def particular_torque(A, load):
    """Minimum-norm torques ``A^+T f = A (A^T A)^-1 f`` that balance the load.

    Parameters
    ----------
    A : array-like, shape (N, p, 2)
    load : array-like, shape (2,) or (N, 2)

    Returns
    -------
    tau : ndarray, shape (N, p)
    """
    A = np.asarray(A, dtype=float)
    f = np.broadcast_to(np.asarray(load, dtype=float), A.shape[:1] + (2,))
    if not np.any(f):
        return np.zeros(A.shape[:2])
    G = inverse_2x2(np.einsum("npi,npj->nij", A, A))
    return np.einsum("npi,nij,nj->np", A, G, f)


def net_force(A, tau):
    """End-effector force ``A^T tau`` that joint torques exert, shape (N, ..., p) -> (N, ..., 2)."""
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
        Orthonormal basis ``N`` of the preload space, ``d = p - 2``.
    particular : ndarray, shape (N, p)
        ``tau_0 = A^+T f``.
    load : ndarray, shape (2,)
    """

    kind: str
    basis: np.ndarray
    particular: np.ndarray
    load: np.ndarray

    @property
    def dim(self) -> int:
        return int(self.basis.shape[-1])

    def torques(self, u):
        """Torques for preload coordinates ``u``, shape (N, ..., d) -> (N, ..., p)."""
        u = np.asarray(u, dtype=float)
        b = self.basis.reshape(self.basis.shape[:1] + (1,) * (u.ndim - 2) + self.basis.shape[1:])
        t0 = self.particular.reshape(self.particular.shape[:1] + (1,) * (u.ndim - 2) + self.particular.shape[1:])
        return t0 + np.einsum("...pd,...d->...p", b, u)


def preload_space(config: Configuration, kind: str = "consistent", load=None) -> PreloadSpace:
    """The preload space of SPEC section 5 at every pose of a configuration.

    Parameters
    ----------
    config : Configuration
    kind : {"consistent", "paper"}
    load : array-like, shape (2,), optional
        External force on the end-effector that the springs balance (default zero).

    Returns
    -------
    PreloadSpace
    """
    if kind not in PRELOAD_SPACES:
        raise OptionError(f"unknown preload space {kind!r}; allowed: {', '.join(PRELOAD_SPACES)}")
    f = as_load(load)
    A = config.A
    M = np.swapaxes(A, -1, -2) if kind == "consistent" else constraint_jacobian(config)
    return PreloadSpace(kind, null_space(M), particular_torque(A, f), f)
