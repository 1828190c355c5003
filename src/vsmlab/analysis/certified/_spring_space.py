r"""Every spring torque as an affine function of one control vector ``z = (u, sigma)``.

At a pose the net joint torques are ``tau = tau_0 + N u`` (:func:`~vsmlab.analysis.preload_space`).  A VIA
holding net torque ``t_j`` has a free co-contraction; with ``sigma_v = t_1 + t_2`` (the sum of its two spring
torques) its springs hold

.. math:: t_1 = (t_j + \sigma_v) / 2, \qquad t_2 = (\sigma_v - t_j) / 2,

so that ``t_1 - t_2 = t_j``.  Every spring torque is then affine in ``z = (u, sigma)`` (``m = d + v``
coordinates: the preload and one co-contraction per VIA), ``t_s = c_s + B_s z``, and the feasible set
``{z : |t_s| <= s(gamma_max)}`` is a polytope.  The Cartesian stiffness is the congruence over the springs,

.. math:: K_x(z) = \sum_s \kappa_s(t_s) \, a_{j(s)} a_{j(s)}^T \;\Big(+ \sum_j \tau_j H_j\Big),

``a_j`` the row of ``A`` of the spring's joint and ``kappa_s(t) = s'(s^{-1}(t))``.  This view serves the
directional ranges (:mod:`vsmlab.analysis.certified._directional`, whose branch and bound runs over ``z``) and the
inverse problem (:mod:`vsmlab.analysis._control`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...model import VIA
from ._tables import kappa_table
from .._kinematics import Configuration, actuated_hessians
from .._preload import as_load, preload_space

__all__ = ["SpringSpace", "SpringState", "spring_space", "spring_state", "initial_box", "grid_points",
           "feasibility_step"]


@dataclass(frozen=True)
class SpringSpace:
    """Spring torques ``t = offset + basis z`` at every pose, and what the stiffness needs.

    Attributes
    ----------
    mechanism : Mechanism
    kind : str
        The preload space (``"consistent"`` or ``"paper"``).
    load : ndarray, shape (2,)
        ``(fx, fy)``; a platform's ``(fx, fy, mz)``, shape (3,).
    A : ndarray, shape (N, S, 2)
        For every spring the row of ``A`` of its joint (N, S, 3 for a platform).
    basis : ndarray, shape (N, S, m)
        ``B``: ``m = d + v`` columns, the preload's ``d`` then one co-contraction per VIA.
    offset : ndarray, shape (N, S)
        ``c``: spring torques at ``z = 0``.
    caps : ndarray, shape (S,)
        ``s(gamma_max)`` of every spring.
    laws : tuple of SpringLaw, length S
    joint : ndarray of int, shape (S,)
        The actuated coordinate of every spring.
    sign : ndarray, shape (S,)
        ``+1`` (an SEA, a VIA's first spring) or ``-1`` (a VIA's second spring): ``tau_j = sum sign_s t_s``.
    hessians : ndarray, shape (N, S, 2, 2), or None
        (N, S, 3, 3) for a platform: ``sign_s H_{j(s)}`` with the geometric term, so that ``sum_s t_s H_s = sum_j tau_j H_j``.
    d : int
        Preload dimension.
    q : ndarray, shape (N, p)
        The actuated joint coordinates (for the motor positions).
    """

    mechanism: object
    kind: str
    load: np.ndarray
    A: np.ndarray
    basis: np.ndarray
    offset: np.ndarray
    caps: np.ndarray
    laws: tuple
    joint: np.ndarray
    sign: np.ndarray
    hessians: np.ndarray | None
    d: int
    q: np.ndarray

    @property
    def m(self) -> int:
        """Number of control coordinates ``m = d + v``."""
        return int(self.basis.shape[-1])

    @property
    def n_poses(self) -> int:
        """Number of poses ``N``."""
        return int(self.basis.shape[0])

    @property
    def tables(self) -> list:
        """The ``kappa`` table of every spring (:func:`~vsmlab.analysis.certified._tables.kappa_table`)."""
        return [kappa_table(law) for law in self.laws]

    def groups(self) -> list:
        """``[(law, columns)]``: the springs of each distinct law, so each law is evaluated once."""
        seen = {}
        for s, law in enumerate(self.laws):
            seen.setdefault(law, []).append(s)
        return [(law, np.array(cols, dtype=np.intp)) for law, cols in seen.items()]

    def torques(self, pose, z):
        """Spring torques ``c + B z`` of rows ``z`` (R, m) at poses ``pose`` (R,): shape (R, S)."""
        t = self.offset[pose]
        for a in range(self.basis.shape[-1]):
            t = t + self.basis[pose, :, a] * z[:, a, None]
        return t

    def feasible(self, pose, z, rtol: float = 1e-12):
        """Whether every spring torque of rows ``z`` is within its capacity, shape (R,)."""
        return np.all(np.abs(self.torques(pose, z)) <= self.caps * (1.0 + rtol), axis=-1)

    def subset(self, index) -> "SpringSpace":
        """The space at some of its poses (a boolean mask or an index array)."""
        h = None if self.hessians is None else self.hessians[index]
        return SpringSpace(self.mechanism, self.kind, self.load, self.A[index], self.basis[index],
                           self.offset[index], self.caps, self.laws, self.joint, self.sign, h, self.d, self.q[index])


def spring_space(config: Configuration, *, space: str = "consistent", load=None,
                 geometric: bool = False) -> SpringSpace:
    """The affine spring torques of SPEC section 11 at every pose of a configuration.

    Parameters
    ----------
    config : Configuration
        Valid poses (others give NaN rows).
    space : {"consistent", "paper"}, optional
    load : array-like, shape (2,), optional
        ``(fx, fy)``; on a platform ``(fx, fy[, mz])``.
    geometric : bool, optional
        Keep the Hessians of the geometric term.

    Returns
    -------
    SpringSpace
    """
    mech = config.mechanism
    f = as_load(load, config.A.shape[-1])  # a platform's (fx, fy[, mz])
    sp = preload_space(config, space, f)
    N, p, d = sp.basis.shape
    vias = [j for j, c in enumerate(mech.actuated) if isinstance(c.joint, VIA)]
    m = d + len(vias)
    rows_A, rows_B, rows_c, caps, laws, joint, sign = [], [], [], [], [], [], []
    H = actuated_hessians(config) if geometric else None
    rows_H = []
    for j, c in enumerate(mech.actuated):
        law = c.joint.spring
        Nj = np.zeros((N, m))
        Nj[:, :d] = sp.basis[:, j, :]
        if isinstance(c.joint, VIA):
            v = d + vias.index(j)
            for sgn in (1.0, -1.0):  # t_1 = (t + sigma) / 2, t_2 = (sigma - t) / 2
                B = 0.5 * sgn * Nj
                B[:, v] = 0.5
                rows_B.append(B)
                rows_c.append(0.5 * sgn * sp.particular[:, j])
                rows_A.append(config.A[:, j])
                caps.append(law.torque_max)
                laws.append(law)
                joint.append(j)
                sign.append(sgn)
                if H is not None:
                    rows_H.append(sgn * H[:, j])
        else:
            rows_B.append(Nj)
            rows_c.append(sp.particular[:, j])
            rows_A.append(config.A[:, j])
            caps.append(law.torque_max)
            laws.append(law)
            joint.append(j)
            sign.append(1.0)
            if H is not None:
                rows_H.append(H[:, j])
    hess = np.stack(rows_H, axis=1) if H is not None else None
    return SpringSpace(mech, sp.kind, f, np.stack(rows_A, axis=1), np.stack(rows_B, axis=1),
                       np.stack(rows_c, axis=1), np.array(caps), tuple(laws), np.array(joint, dtype=np.intp),
                       np.array(sign), hess, d, config.q_actuated)


@dataclass(frozen=True)
class SpringState:
    """The exact state of rows ``z`` (R, m): spring torques, deflections, stiffness, energy and derivatives.

    Attributes
    ----------
    torque : ndarray, shape (R, S)
        Spring torques ``t_s``.
    deflection : ndarray, shape (R, S)
        ``gamma_s = s^-1(t_s)``.
    kappa, dkappa : ndarray, shape (R, S)
        Spring stiffness ``s'(gamma_s)`` and its torque derivative ``s''(gamma) / s'(gamma)`` (None without
        ``derivatives``).
    K : ndarray, shape (R, 2, 2)
        Cartesian stiffness ((R, 3, 3) for a platform).
    dK : ndarray, shape (R, m, 2, 2)
        ``d K / d z_a`` (None without ``derivatives``).
    energy : ndarray, shape (R,)
        Stored spring energy ``sum_s U_s(gamma_s)``.
    denergy : ndarray, shape (R, m)
        ``d U / d z = sum_s (t_s / kappa_s) B_s`` (None without ``derivatives``).
    """

    torque: np.ndarray
    deflection: np.ndarray
    kappa: np.ndarray
    dkappa: np.ndarray
    K: np.ndarray
    dK: np.ndarray
    energy: np.ndarray
    denergy: np.ndarray


def spring_state(ss: SpringSpace, pose, z, *, energy: bool = True, derivatives: bool = True) -> SpringState:
    """The exact :class:`SpringState` of rows ``z`` (R, m) at poses ``pose`` (R,).

    Torques beyond a spring's capacity are clipped to it (the caller keeps ``z`` feasible).  With
    ``energy=False`` the energy is left NaN (it costs a quadrature per spring).  With ``derivatives=False``
    ``dkappa``, ``dK`` and ``denergy`` are None: a caller that needs ``K`` alone (the seeds' and the extremes'
    values) skips two thirds of the work; ``K`` is the same either way, bit for bit.
    """
    z = np.asarray(z, dtype=float)
    t = np.clip(ss.torques(pose, z), -ss.caps, ss.caps)
    g = np.empty_like(t)
    k = np.empty_like(t)
    dk = np.empty_like(t)
    U = np.empty_like(t)
    for law, cols in ss.groups():
        gg = law.inverse(t[:, cols], clip=True)
        g[:, cols] = gg
        k[:, cols] = law.stiffness(gg)
        if derivatives:
            dk[:, cols] = law.curvature(gg) / k[:, cols]
        U[:, cols] = law.energy(gg) if energy else np.nan
    A = ss.A[pose]
    if A.shape[-1] == 3:
        return _platform_state(ss, pose, t, g, k, dk, U, derivatives)
    a0, a1 = A[..., 0], A[..., 1]
    w = np.stack([a0 * a0, a0 * a1, a1 * a1], axis=-1)  # (R, S, 3)
    e = np.sum(k[..., None] * w, axis=1)
    if ss.hessians is not None:
        Hs = ss.hessians[pose]
        He = np.stack([Hs[..., 0, 0], Hs[..., 0, 1], Hs[..., 1, 1]], axis=-1)  # (R, S, 3)
        e = e + np.sum(t[..., None] * He, axis=1)
    K = _matrix(e)
    energy = np.sum(U, axis=-1)
    if not derivatives:
        return SpringState(t, g, k, None, K, None, energy, None)
    B = ss.basis[pose]
    de = np.sum((dk[..., None] * B)[..., None] * w[:, :, None, :], axis=1)  # (R, m, 3)
    if ss.hessians is not None:
        de = de + np.sum(B[..., None] * He[:, :, None, :], axis=1)
    dK = _matrix(de)
    denergy = np.sum((t / k)[..., None] * B, axis=1)
    return SpringState(t, g, k, dk, K, dK, energy, denergy)


def _platform_state(ss: SpringSpace, pose, t, g, k, dk, U, derivatives: bool) -> SpringState:
    """:func:`spring_state`'s stiffness of a platform: 3x3 ``K_X`` (rows ``x, y, phi``), summed spring by spring
    (elementwise, so a row's value does not depend on the rows beside it)."""
    A = ss.A[pose]
    S = A.shape[1]
    aa = A[..., :, None] * A[..., None, :]  # (R, S, 3, 3)
    K = np.zeros(A.shape[:1] + (3, 3))
    for s in range(S):
        K = K + k[:, s, None, None] * aa[:, s]
    Hs = None if ss.hessians is None else ss.hessians[pose]
    if Hs is not None:
        for s in range(S):
            K = K + t[:, s, None, None] * Hs[:, s]
    energy = np.sum(U, axis=-1)
    if not derivatives:
        return SpringState(t, g, k, None, K, None, energy, None)
    B = ss.basis[pose]
    dK = np.zeros(A.shape[:1] + (B.shape[-1], 3, 3))
    for s in range(S):
        dK = dK + (dk[:, s, None] * B[:, s])[..., None, None] * aa[:, s, None]
        if Hs is not None:
            dK = dK + B[:, s, :, None, None] * Hs[:, s, None]
    denergy = np.sum((t / k)[..., None] * B, axis=1)
    return SpringState(t, g, k, dk, K, dK, energy, denergy)


def _matrix(e):
    """Symmetric 2x2 matrices from their entries ``(K11, K12, K22)`` in the last axis."""
    out = np.empty(e.shape[:-1] + (2, 2))
    out[..., 0, 0] = e[..., 0]
    out[..., 0, 1] = out[..., 1, 0] = e[..., 1]
    out[..., 1, 1] = e[..., 2]
    return out


def initial_box(ss: SpringSpace):
    """A box of ``z`` that holds the feasible polytope at every pose: ``z = P (t - c)`` with ``P = B^+``.

    Returns
    -------
    centre, half : ndarray, shape (N, m)
    """
    B = ss.basis
    BtB = np.einsum("nsa,nsb->nab", B, B)
    ok = np.all(np.isfinite(BtB), axis=(1, 2))
    P = np.zeros((B.shape[0], B.shape[2], B.shape[1]))
    if np.any(ok):
        P[ok] = np.linalg.solve(BtB[ok], np.swapaxes(B[ok], 1, 2))
    off = np.where(np.isfinite(ss.offset), ss.offset, 0.0)
    centre = -np.einsum("nas,ns->na", P, off)
    half = np.einsum("nas,s->na", np.abs(P), ss.caps) * (1.0 + 1e-12)
    return centre, half


def grid_points(ss: SpringSpace, per_axis: int, *, vertices: bool = True):
    """Feasible points of a regular grid over each pose's box, plus for ``m = 2`` the polytope's vertices.

    Parameters
    ----------
    ss : SpringSpace
    per_axis : int
        Grid points per coordinate (the box's ends included).
    vertices : bool, optional
        Add the vertices (``m = 2``) or the interval's ends (``m = 1``); False gives the grid alone.

    Returns
    -------
    pose : ndarray of int, shape (R,)
    z : ndarray, shape (R, m)
        Only feasible points, grouped by pose.
    """
    N, m = ss.n_poses, ss.m
    centre, half = initial_box(ss)
    g = np.linspace(-1.0, 1.0, per_axis) * (1.0 - 1e-9)  # the box's faces may touch a capacity: stay inside
    unit = np.stack(np.meshgrid(*([g] * m), indexing="ij"), axis=-1).reshape(-1, m) if m else np.zeros((1, 0))
    pose = np.repeat(np.arange(N), unit.shape[0])
    z = (centre[:, None, :] + half[:, None, :] * unit[None]).reshape(-1, m)
    if vertices and m == 2:
        vp, vz = _vertices(ss)
        pose, z = np.concatenate([pose, vp]), np.concatenate([z, vz])
    elif vertices and m == 1:  # the ends of the feasible interval
        lo, hi = _interval(ss)
        pose = np.concatenate([pose, np.arange(N), np.arange(N)])
        z = np.concatenate([z, lo[:, None], hi[:, None]])
    ok = np.isfinite(z).all(axis=1)
    ok[ok] = ss.feasible(pose[ok], z[ok], 1e-9)
    order = np.argsort(pose[ok], kind="stable")
    return pose[ok][order], z[ok][order]


def _interval(ss: SpringSpace):
    """The feasible interval ``[lo, hi]`` of ``z`` for ``m = 1`` at every pose, shape (N,) each."""
    b = ss.basis[..., 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        a = (-ss.caps - ss.offset) / b
        c = (ss.caps - ss.offset) / b
    lo = np.max(np.where(b > 0, a, np.where(b < 0, c, -np.inf)), axis=1)
    hi = np.min(np.where(b > 0, c, np.where(b < 0, a, np.inf)), axis=1)
    return lo, hi


def _vertices(ss: SpringSpace):
    """Vertices of the feasible polygon (``m = 2``): feasible intersections of pairs of constraint lines."""
    S = ss.basis.shape[1]
    normals = np.concatenate([ss.basis, -ss.basis], axis=1)  # (N, 2S, 2): n . z <= cap - (+-c)
    rhs = np.concatenate([ss.caps - ss.offset, ss.caps + ss.offset], axis=1)
    i, j = np.triu_indices(2 * S, 1)
    M = np.stack([normals[:, i], normals[:, j]], axis=2)  # (N, P, 2, 2)
    r = np.stack([rhs[:, i], rhs[:, j]], axis=-1)
    det = M[..., 0, 0] * M[..., 1, 1] - M[..., 0, 1] * M[..., 1, 0]
    ok = np.abs(det) > 1e-12 * np.maximum(1.0, np.abs(M).sum(axis=(-1, -2))) ** 2
    safe = np.where(ok, det, 1.0)
    z0 = (M[..., 1, 1] * r[..., 0] - M[..., 0, 1] * r[..., 1]) / safe
    z1 = (M[..., 0, 0] * r[..., 1] - M[..., 1, 0] * r[..., 0]) / safe
    pose = np.broadcast_to(np.arange(ss.n_poses)[:, None], ok.shape)
    z = np.stack([z0, z1], axis=-1)
    return pose[ok], z[ok]


def feasibility_step(ss: SpringSpace, pose, z, step):
    """The largest ``alpha`` in ``[0, 1]`` with ``z + alpha step`` feasible (a ratio test), shape (R,)."""
    t = ss.torques(pose, z)
    dt = np.einsum("rsm,rm->rs", ss.basis[pose], step)
    dt = np.where(np.abs(dt) <= 1e-13 * ss.caps, 0.0, dt)  # round-off of a step along a capacity
    cap = ss.caps * (1.0 + 1e-12)  # a point on a capacity by round-off may still move along it
    with np.errstate(divide="ignore", invalid="ignore"):
        room = np.where(dt > 0, (cap - t) / dt, np.where(dt < 0, (-cap - t) / dt, np.inf))
    return np.clip(np.min(np.maximum(room, 0.0), axis=1), 0.0, 1.0)
