r"""Stiffness by direction: principal stiffnesses, ``k_d = d^T K_x d`` and their certified ranges over the preload.

The range at a pose is taken over the control vector ``z = (u, sigma)`` of
:mod:`vsmlab.analysis.certified._spring_space` (the preload and every VIA's co-contraction), whose feasible set is a
polytope.  Four objectives:

- ``kdir``: ``k_d = d^T K_x d`` for a unit direction ``d = (cos a, sin a)``;
- ``lambda-min``, ``lambda-max``: the eigenvalues (principal stiffnesses) of ``K_x``;
- ``anisotropy``: ``lambda_max / lambda_min`` (where ``K_x`` is positive definite).

A certified branch and bound over boxes of ``z``, for all poses (and directions) at once in flat arrays, on
the search driver of ``ln det K_x`` (:func:`vsmlab.analysis.certified._driver.branch_and_bound`, with the
quantity :class:`FormQuantity`; the box arithmetic is :mod:`._forms`'s).  It searches the polytope face by face (SPEC section 11, "faces and critical
points"): every vertex is evaluated exactly, and each face of dimension ``k = 1 .. m`` (the interior last) is
searched for the critical points of the objective along it only: a box whose gradient enclosure along the face
excludes 0 is dropped, for its extremes lie on lower-dimensional faces.  The bounds of a box come from *forms*
``f_M(z) = tr(M K_x(z))`` (``M``
symmetric): ``f_M`` is linear in the spring stiffnesses and (geometric term) in ``z``, so

- a natural bound takes every spring stiffness at the end of its enclosure that the sign of its weight
  ``a_s^T M a_s`` asks for;
- a centred bound ``f_M(c) + grad f_M(xi) . (z - c)`` encloses the gradient with the tables' slope
  enclosures; it shrinks with the square of the box near a stationary point.

``k_d`` is the form of ``M = d d^T``.  Let ``v, w`` be the unit eigenvectors of ``K_x`` at the box's centre
(largest, smallest eigenvalue), and ``p = v^T K v``, ``s = w^T K w``, ``q = v^T K w`` forms over the box.  Then
with ``e = q^2 / (p - s)`` (where ``p - s > 0`` on the box)

.. math:: p \le \lambda_{\max} \le p + e, \qquad s - e \le \lambda_{\min} \le s,

and ``q = 0`` at the centre, so ``e`` is of second order.  Without the geometric term ``K_x`` is
Loewner-monotone in every spring stiffness, so the eigenvalues at the lower and upper stiffnesses bound
them too (with it, Weyl's inequality adds the spectral norm of the geometric term's variation over the box).
The anisotropy lies between ``p / s`` and ``(p + e) / (s - e)``; ``p / s`` has a centred bound (a ratio of
forms), and the natural ``lambda_max`` / ``lambda_min`` bounds are kept as well.

A pose stops when the gap between its best value and its bound is within ``tol`` relative, or when its
budget of levels or boxes is spent (``certified`` False then).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..._shared import check_progress, report_progress
from ...errors import InputError, OptionError
from ._driver import DEFAULT_LEVELS, branch_and_bound
from ._forms import FormProblem, eig_parts
from ._problem import BoxBounds, FacePoints
from .._kinematics import Configuration
from ._spring_space import (SpringSpace, feasibility_step, grid_points, initial_box, spring_space,
                            spring_state)
from .._stiffness import quadratic_form

__all__ = ["DIRECTIONAL_QUANTITIES", "DirectionalExtreme", "DirectionalRange", "PrincipalStiffness",
           "principal_stiffness", "directional_stiffness", "directional_range", "unit_direction",
           "check_direction", "DEFAULT_RTOL", "StiffnessEnvelope", "stiffness_envelope", "support_curve",
           "eig_parts", "quantity_values", "FormQuantity"]

#: The objectives of :func:`directional_range`.
DIRECTIONAL_QUANTITIES = ("kdir", "lambda-min", "lambda-max", "anisotropy")
#: Default relative tolerance of the certificates: the gap at which a pose stops, relative to its value.
DEFAULT_RTOL = 1e-6
#: Live boxes per batch; more rows are searched in chunks.
_MAX_BOXES = 200_000
#: Grid points per control coordinate that seed the incumbents (the polytope's vertices are added; the faces'
#: searches find the extremes, the seeds only prune sooner).
_SEED_POINTS = 5
#: A pose's budget of live boxes in one face dimension's search: beyond it the pose stops, not certified (its
#: open boxes' bounds stay in its gap).  Decided per pose, so that a pose's result is the same alone or in a batch.
_MAX_LIVE_PER_POSE = 8192
#: Seeds per pose (its best ones) from which the incumbents of the extremes an isotropic ``K_x`` may hold are
#: polished (:func:`_polish_isotropy`).
_POLISH_STARTS = 4
#: Segments searched by chords where they apply (:func:`_chord_applies`); False: by the boxes, as the tests
#: compare them.
_CHORDS = True


# --------------------------------------------------------------------------------------------------
# pointwise quantities
# --------------------------------------------------------------------------------------------------
def check_direction(direction_deg):
    """Directions in degrees as a float array; an :class:`~vsmlab.errors.InputError` for NaN or infinity.

    Parameters
    ----------
    direction_deg : float or array-like, shape (N,)

    Returns
    -------
    ndarray, shape () or (N,)
    """
    try:
        a = np.asarray(direction_deg, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"direction {direction_deg!r} must be a number of degrees from the x axis") from None
    if not np.all(np.isfinite(a)):
        raise InputError(f"direction {direction_deg!r} must be a finite number of degrees from the x axis "
                         "(e.g. 30)")
    return a


def unit_direction(direction_deg):
    """``d = (cos a, sin a)`` for angles ``a`` in degrees from the x axis, shape ``(..., 2)``.

    Raises
    ------
    InputError
        For a NaN or infinite angle.
    """
    a = np.radians(check_direction(direction_deg))
    return np.stack([np.cos(a), np.sin(a)], axis=-1)


@dataclass(frozen=True)
class PrincipalStiffness:
    """Principal stiffnesses and directions of symmetric 2x2 stiffness matrices.

    Attributes
    ----------
    values : ndarray, shape (..., 2)
        ``lambda_min``, ``lambda_max``.
    vectors : ndarray, shape (..., 2, 2)
        Unit eigenvectors as columns, ``vectors[..., :, i]`` for ``values[..., i]``.
    angle_deg : ndarray, shape (..., 2)
        Their directions in degrees from the x axis, in ``[0, 180)``.
    """

    values: np.ndarray
    vectors: np.ndarray
    angle_deg: np.ndarray

    @property
    def anisotropy(self) -> np.ndarray:
        """``lambda_max / lambda_min`` (``inf`` where ``lambda_min <= 0``), shape (...)."""
        lo, hi = self.values[..., 0], self.values[..., 1]
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(lo > 0, hi / np.where(lo > 0, lo, 1.0), np.inf)


def principal_stiffness(K) -> PrincipalStiffness:
    """Eigenvalues and eigenvectors of symmetric 2x2 matrices in closed form.

    The eigenvector of the largest eigenvalue of ``[[a, b], [b, c]]`` lies at the angle
    ``0.5 atan2(2 b, a - c)``; the other is perpendicular.

    Parameters
    ----------
    K : array-like, shape (..., 2, 2)

    Returns
    -------
    PrincipalStiffness

    Examples
    --------
    >>> import numpy as np
    >>> ps = principal_stiffness(np.array([[2.0, 0.0], [0.0, 8.0]]))
    >>> ps.values.tolist(), ps.angle_deg.tolist(), float(ps.anisotropy)
    ([2.0, 8.0], [0.0, 90.0], 4.0)
    """
    K = np.asarray(K, dtype=float)
    a, b, c = K[..., 0, 0], 0.5 * (K[..., 0, 1] + K[..., 1, 0]), K[..., 1, 1]
    mean, rad = eig_parts(a, b, c)
    theta = 0.5 * np.arctan2(2.0 * b, a - c)
    ct, st = np.cos(theta), np.sin(theta)
    vectors = np.stack([np.stack([-st, ct], axis=-1), np.stack([ct, st], axis=-1)], axis=-1)
    big = np.degrees(theta) % 180.0
    angle = np.stack([(big + 90.0) % 180.0, big], axis=-1)
    return PrincipalStiffness(np.stack([mean - rad, mean + rad], axis=-1), vectors, angle)


def directional_stiffness(K, direction_deg):
    """``k_d = d^T K d`` for ``d = (cos a, sin a)``, ``a`` in degrees from the x axis.

    Parameters
    ----------
    K : array-like, shape (N, 2, 2) or (2, 2)
    direction_deg : float or array-like, shape (N,)

    Returns
    -------
    ndarray, shape (N,) (or () for one matrix and one angle)

    Raises
    ------
    InputError
        For a NaN or infinite direction.

    Examples
    --------
    >>> import numpy as np
    >>> float(directional_stiffness(np.array([[2.0, 0.0], [0.0, 8.0]]), 90.0))
    8.0
    """
    d = unit_direction(direction_deg)
    return quadratic_form(d, K)


def quantity_values(K, quantity, d=None):
    """The quantity (one of :data:`DIRECTIONAL_QUANTITIES`) at exact matrices ``K`` (R, 2, 2); ``d`` (R, 2) the
    unit directions of ``kdir``: shape (R,); the anisotropy is ``+inf`` where ``K`` is not positive definite."""
    if quantity == "kdir":
        return quadratic_form(d, K)
    mean, rad = eig_parts(K[:, 0, 0], K[:, 0, 1], K[:, 1, 1])
    lo, hi = mean - rad, mean + rad
    if quantity == "lambda-min":
        return lo
    if quantity == "lambda-max":
        return hi
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(lo > 0, hi / np.where(lo > 0, lo, 1.0), np.inf)


# --------------------------------------------------------------------------------------------------
# the search
# --------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class DirectionalExtreme:
    """One extreme (min or max) of a directional quantity at every pose.

    Attributes
    ----------
    value : ndarray, shape (N,)
        The extreme found (exact, at ``z``); NaN where infeasible.
    bound : ndarray, shape (N,)
        A certified lower bound of the true minimum, or upper bound of the true maximum.
    gap : ndarray, shape (N,)
        ``|bound - value|``.
    z : ndarray, shape (N, m)
        Its control vector (the preload, then every VIA's co-contraction ``sigma = t_1 + t_2``).
    K : ndarray, shape (N, 2, 2)
        ``K_x`` there.
    """

    value: np.ndarray
    bound: np.ndarray
    gap: np.ndarray
    z: np.ndarray
    K: np.ndarray


@dataclass(frozen=True)
class DirectionalRange:
    """The range of a directional quantity over the preload (and co-contractions) at a batch of poses.

    Attributes
    ----------
    quantity : str
        One of :data:`DIRECTIONAL_QUANTITIES`.
    x : ndarray, shape (N, 2)
    direction_deg : ndarray, shape (N,) or None
        The direction of ``kdir`` (degrees from the x axis).
    feasible : ndarray of bool, shape (N,)
        The pose is in the workspace and can hold the load.
    minimum, maximum : DirectionalExtreme
    certified : ndarray of bool, shape (N,)
        Both gaps are within the tolerance (relative to the value).
    """

    quantity: str
    x: np.ndarray
    direction_deg: np.ndarray | None
    feasible: np.ndarray
    minimum: DirectionalExtreme
    maximum: DirectionalExtreme
    certified: np.ndarray

    @property
    def gap(self) -> np.ndarray:
        """The larger of the two gaps at every pose, shape (N,)."""
        return np.fmax(self.minimum.gap, self.maximum.gap)


def _best(groups, score, n):
    """Per group the largest score and the index of an item that has it (-1 where a group has none)."""
    top = np.full(n, -np.inf)
    np.maximum.at(top, groups, score)
    # +inf is a value (the anisotropy of a K_x that is not positive definite), -inf none
    hit = np.flatnonzero((score == top[groups]) & (score > -np.inf))
    index = np.full(n, -1)
    index[groups[hit][::-1]] = hit[::-1]  # the first item of each group that attains its best
    return top, index


# --------------------------------------------------------------------------------------------------
# the search: the faces of the polytope, each for its critical points
# --------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Faces:
    """The ``k``-dimensional faces of every pose's polytope, each a spring space of its own.

    A face holds ``m - k`` springs at a capacity, ``t_s = s cap_s`` for ``s`` in ``I``; on it
    ``z = z0 + T v`` with ``T`` an orthonormal basis of the null space of ``B_I`` (``v`` in ``R^k``).

    Attributes
    ----------
    space : SpringSpace or None
        Over the faces (its poses are the faces): torques ``offset + basis v``, the active ones exactly at
        their capacities and with zero rows; None for the vertices (``k = 0``, points with nothing to search).
    owner : ndarray of int, shape (F,)
        The pose of every face.
    z0 : ndarray, shape (F, m)
    T : ndarray, shape (F, m, k)
    valid : ndarray of bool, shape (F,)
        The choice is a face (independent, finite rows).  Every pose has the same number of choices, in the same
        order, so that a pose's faces form one group of the search (:func:`_driver.branch_and_bound`'s
        ``group_size``); a choice that is no face has NaN torques and holds no point.
    """

    space: SpringSpace
    owner: np.ndarray
    z0: np.ndarray
    T: np.ndarray
    valid: np.ndarray

    @cached_property
    def forms(self) -> FormProblem:
        """The box arithmetic over the faces (:class:`FormProblem`), built once for both extremes' searches."""
        return FormProblem(self.space)

    def z(self, face, v):
        """Control vectors ``z0 + T v`` of rows ``v`` (R, k) on faces ``face`` (R,): shape (R, m)."""
        return self.z0[face] + np.einsum("rmk,rk->rm", self.T[face], v)


def _faces(ss: SpringSpace, k: int, mirror: bool = False) -> _Faces:
    """Every ``k``-face candidate of every pose: each choice of ``m - k`` springs and of their signs (a choice
    whose constraint rows are dependent gives a face that an independent subset gives too: it is kept as no
    face, ``valid`` False); empty faces are found empty by the search.  With ``mirror`` (``0 < k < m`` of a
    mirror-symmetric space, :func:`_mirror_symmetric`) only the faces whose first active spring is at ``+cap``:
    the others are their mirror images ``-F``."""
    N, S, m = ss.basis.shape
    r = m - k
    if r == 0:
        return _Faces(ss, np.arange(N), np.zeros((N, m)), np.broadcast_to(np.eye(m), (N, m, m)).copy(),
                      np.ones(N, dtype=bool))
    combos = [(I, sg) for I in itertools.combinations(range(S), r) for sg in itertools.product((1.0, -1.0), repeat=r)
              if not (mirror and sg[0] < 0)]
    idx = np.array([c[0] for c in combos], dtype=np.intp)  # (C, r)
    sgn = np.array([c[1] for c in combos])  # (C, r)
    C = len(combos)
    BI = ss.basis[:, idx, :]  # (N, C, r, m)
    rhs = sgn[None] * ss.caps[idx][None] - ss.offset[:, idx]  # (N, C, r)
    flat = BI.reshape(N * C, r, m)
    b = rhs.reshape(N * C, r)
    # a choice's rows and right-hand side are finite where its springs' rows and offsets are (the caps are
    # finite): judged per spring, then gathered, rather than over every choice's copy of them
    finite = np.all(np.isfinite(ss.basis), axis=2) & np.isfinite(ss.offset)  # (N, S)
    ok = np.all(finite[:, idx], axis=2).reshape(N * C)
    z0 = np.zeros((N * C, m))
    T = np.zeros((N * C, m, k))
    if k == 0 and m == 2:
        # a polygon's vertices: two constraint lines meet where Cramer's rule puts them, a tenth of the batched QR's
        # time; their rows are independent as the QR below judges them, by its pivots |b_1| and |det| / |b_1|
        z0, ok = _line_intersections(flat, b, ok)
    elif k == 1 and m == 2:
        # a polygon's edges: the line n . z = rhs has its least-norm point rhs n / |n|^2 and the direction n
        # turned a quarter, in closed form (the batched QR took a fifth of a k_d range's set-up); its row is
        # independent as the QR judged it, where its one pivot |n| is not 0.  The direction's sign is the one
        # the QR's Householder reflection gives wherever n_1 != 0, so that the edges' boxes lie as they did
        n = np.where(ok[:, None], flat[:, 0, :], 0.0)
        norm = np.hypot(n[:, 0], n[:, 1])
        ok &= norm > 0.0
        safe = np.where(ok, norm, 1.0)
        turn = np.where(n[:, 0] >= 0.0, 1.0, -1.0) / safe
        z0 = np.where(ok[:, None], (np.where(ok, b[:, 0], 0.0) / (safe * safe))[:, None] * n, 0.0)
        T[:, 0, 0] = np.where(ok, -n[:, 1] * turn, 0.0)
        T[:, 1, 0] = np.where(ok, n[:, 0] * turn, 0.0)
    elif np.any(ok):
        # B_I^T = Q R (complete): Q's first r columns span the rows of B_I, the others its null space
        Q, R = np.linalg.qr(np.swapaxes(flat[ok], 1, 2), mode="complete")
        diag = np.abs(np.diagonal(R[:, :r, :r], axis1=1, axis2=2))
        # independent rows: no pivot lost in the round-off of the largest
        ind = np.min(diag, axis=1) > 1e-9 * np.maximum(np.max(diag, axis=1), 1e-300)
        Rt = np.swapaxes(R[:, :r, :r], 1, 2)
        Rt = np.where(ind[:, None, None], Rt, np.eye(r))
        y = np.linalg.solve(Rt, b[ok][..., None])[..., 0]  # R^T y = rhs, z0 = Q_r y: the least-norm point
        z0[ok] = np.einsum("fmi,fi->fm", Q[:, :, :r], y)
        T[ok] = Q[:, :, r:]
        ok[ok] = ind
    owner = np.repeat(np.arange(N), C)
    if k == 0:  # the vertices: points, no space to search (only their z0 are read, :func:`_vertex_points`)
        return _Faces(None, owner, z0, T, ok)
    B = np.where(np.isfinite(ss.basis), ss.basis, 0.0)[owner]  # (F, S, m)
    offset = ss.offset[owner] + np.einsum("fsm,fm->fs", B, z0)
    basis = np.einsum("fsm,fmk->fsk", B, T)
    rows = np.arange(N * C)[:, None]
    which = np.tile(np.arange(C), N)
    offset[rows, idx[which]] = (sgn[which] * ss.caps[idx[which]])  # exactly at the capacities
    basis[rows, idx[which], :] = 0.0
    # no face: no feasible point (NaN torques), and a basis of full rank, so that the search's initial box is
    # defined (it is empty all the same)
    offset[~ok] = np.nan
    basis[~ok] = 0.0
    basis[~ok, :k, :k] = np.eye(k)
    h = None if ss.hessians is None else ss.hessians[owner]
    space = SpringSpace(ss.mechanism, ss.kind, ss.load, ss.A[owner], basis, offset, ss.caps, ss.laws, ss.joint,
                        ss.sign, h, ss.d, ss.q[owner])
    return _Faces(space, owner, z0, T, ok)


def _line_intersections(rows, rhs, ok):
    """The intersections of pairs of lines ``rows z = rhs`` in the plane (the vertices of :func:`_faces`).

    Parameters
    ----------
    rows : ndarray, shape (F, 2, 2)
        Every pair's two normals (rows), finite where ``ok``.
    rhs : ndarray, shape (F, 2)
    ok : ndarray of bool, shape (F,)
        The pairs with finite rows.

    Returns
    -------
    z : ndarray, shape (F, 2)
        The intersection (0 where there is none).
    independent : ndarray of bool, shape (F,)
        ``ok`` and the rows independent: the pivots of the QR of ``rows^T``, ``|b_1|`` and ``|det| / |b_1|``, the
        smaller above 1e-9 of the larger (as :func:`_faces` judges faces of higher dimension).
    """
    r = np.where(ok[:, None, None], rows, 0.0)
    t = np.where(ok[:, None], rhs, 0.0)
    det = r[:, 0, 0] * r[:, 1, 1] - r[:, 0, 1] * r[:, 1, 0]
    n1 = np.hypot(r[:, 0, 0], r[:, 0, 1])
    with np.errstate(divide="ignore", invalid="ignore"):
        p2 = np.abs(det) / n1
    independent = ok & (np.fmin(n1, p2) > 1e-9 * np.maximum(np.fmax(n1, p2), 1e-300))
    safe = np.where(independent, det, 1.0)
    z = np.stack([(t[:, 0] * r[:, 1, 1] - t[:, 1] * r[:, 0, 1]) / safe,
                  (r[:, 0, 0] * t[:, 1] - r[:, 1, 0] * t[:, 0]) / safe], axis=-1)
    return np.where(independent[:, None], z, 0.0), independent


def _vertex_points(ss: SpringSpace, f: _Faces):
    """The vertices of every pose's polytope (the 0-faces ``f`` that are feasible): pose and ``z``."""
    z = f.z0
    if not z.shape[0]:
        return f.owner[:0], z
    # SpringSpace.feasible's torques, the same operations in the same order, but broadcast over each pose's C
    # choices instead of gathered row by row (every pose has the same choices, in the same order: _faces)
    N, S, m = ss.basis.shape
    zc = z.reshape(N, -1, m)
    t = ss.offset[:, None, :]
    for a in range(m):
        t = t + ss.basis[:, None, :, a] * zc[:, :, a, None]
    ok = f.valid & np.all(np.abs(t) <= ss.caps * (1.0 + 1e-9), axis=-1).reshape(-1)
    return f.owner[ok], z[ok]





def _isotropy_steps(ss: SpringSpace, quantity, sign, rows, z, score, steps: int):
    """Levenberg-Marquardt steps on rows ``(rows, z)`` (R,), (R, m) with scores ``score`` (R,) (``sign * f``) towards
    an isotropic ``K_x``; every step is kept where it is feasible and scores better (the full step, truncated by
    the ratio test, or its half, quarter or eighth: from far away a full Gauss-Newton step often overshoots).

    Returns the rows' new ``z`` and scores.
    """
    m = ss.m
    z = z.copy()
    score = score.copy()
    # A row's step is a function of its own z alone: a row whose step was not taken would try the same step
    # again, so only the rows whose last step was taken go on (``act``, indices into ``rows``).  The candidates are
    # scored without derivatives (a third of spring_state's work, K the same bit for bit) and the derivatives are
    # evaluated for the taken ones alone, the next step's rows (every 20th point of the default map of 4R^RR, geometry
    # 0.4, 0.4, 0.5: the polish 0.32-0.40 -> 0.25-0.34 s in alternating runs, the same results bit for bit)
    act = np.arange(rows.size)
    st = spring_state(ss, rows, z, energy=False)
    # the anisotropy's minimum is 1 wherever isotropy is reachable, and every box then ends at once: worth the
    # fractions' four evaluations per step; for the eigenvalues' extremes an isotropic K_x is only sometimes the
    # extreme (4R^RR: lambda_min's maxima sit at vertices and edges), and the full step alone does
    # (in a 1-D space an isotropic K_x is one point of a segment, which the boxes close in on anyway: 3R^RR under
    # (0, -5), 40 poses, the same boxes in 1.5 times the time with the fractions and more starts)
    fractions = np.array([1.0, 0.5, 0.25, 0.125] if quantity == "anisotropy" and m >= 2 else [1.0])
    for it in range(steps):
        if act.size == 0:
            break
        p_act, z_act = rows[act], z[act]
        if it > 0:
            st = spring_state(ss, p_act, z_act, energy=False)
        K, dK = st.K, st.dK
        mu = 0.5 * (K[:, 0, 0] + K[:, 1, 1])
        F = np.stack([0.5 * (K[:, 0, 0] - K[:, 1, 1]), K[:, 0, 1]], axis=-1) / mu[:, None]
        dmu = 0.5 * (dK[:, :, 0, 0] + dK[:, :, 1, 1])
        J = np.stack([0.5 * (dK[:, :, 0, 0] - dK[:, :, 1, 1]), dK[:, :, 0, 1]], axis=1) / mu[:, None, None]
        J = J - F[:, :, None] * (dmu / mu[:, None])[:, None, :]
        JtJ = np.einsum("rim,rin->rmn", J, J)
        damp = 1e-10 * np.trace(JtJ, axis1=1, axis2=2)[:, None, None] * np.eye(m)
        rhs = -np.einsum("rim,ri->rm", J, F)
        ok = np.all(np.isfinite(JtJ), axis=(1, 2)) & np.all(np.isfinite(rhs), axis=1) & (mu > 0)
        step = np.zeros_like(z_act)
        if np.any(ok):
            try:
                step[ok] = np.linalg.solve(JtJ[ok] + damp[ok] + 1e-300 * np.eye(m), rhs[ok][..., None])[..., 0]
            except np.linalg.LinAlgError:
                break
        cand, top = _best_fraction(ss, quantity, sign, p_act, z_act, step, ok, fractions)
        better = top > score[act]
        taken = act[better]
        z[taken] = cand[better]
        score[taken] = top[better]
        act = taken
    return z, score


def _best_fraction(ss: SpringSpace, quantity, sign, rows, z, step, ok, fractions, d=None):
    """The best of the steps ``z + f alpha step`` over the ``fractions`` ``f`` (F,) of every row (``alpha`` the
    ratio test's, :func:`feasibility_step`), scored ``sign * quantity`` (``-inf`` where infeasible, not ``ok`` or
    NaN); the first fraction that does best.  The candidates' ``K`` comes without derivatives (a caller that steps
    on evaluates them at the candidates it takes).

    Returns
    -------
    cand : ndarray, shape (R, m)
        Every row's best candidate.
    top : ndarray, shape (R,)
        Its score.
    """
    F_, R, m = fractions.size, rows.size, z.shape[1]
    alpha = feasibility_step(ss, rows, z, step)
    every = (z[None] + (fractions[:, None] * alpha[None, :])[..., None] * step[None]).reshape(-1, m)
    p_rep = np.tile(rows, F_)
    K = spring_state(ss, p_rep, every, energy=False, derivatives=False).K
    val = sign * quantity_values(K, quantity, None if d is None else np.tile(d, (F_, 1)))
    val = np.where(ss.feasible(p_rep, every, 1e-12) & np.tile(ok, F_), val, -np.inf).reshape(F_, R)
    val = np.where(np.isnan(val), -np.inf, val)
    pick = np.argmax(val, axis=0)
    return every[pick * R + np.arange(R)], val[pick, np.arange(R)]


def isotropy_excluded(ss: SpringSpace) -> np.ndarray:
    r"""Where no isotropic ``K_x`` is reachable, shape (N,): a sufficient test, per pose.

    Without the geometric term ``w = ((K_11 - K_22) / 2, K_12) = sum_s kappa_s wh_s`` with ``wh_s = ((a_1^2 -
    a_2^2) / 2, a_1 a_2)`` of spring ``s``'s row ``a``, and every ``kappa_s`` lies within its table's enclosure
    ``[l_s, h_s]`` over ``|t| <= cap_s``.  So ``w`` lies in the zonotope ``c + sum_s [-r_s, r_s] wh_s`` (``c = sum_s
    (l_s + h_s) / 2 wh_s``, ``r_s = (h_s - l_s) / 2``), and ``K_x`` is isotropic only where ``w = 0``.  0 lies
    outside the zonotope exactly where some direction ``n`` has ``|n . c| > sum_s r_s |n . wh_s|``; in the plane
    the normals of the generators suffice (a zonotope is the intersection of the slabs of its edges), and the
    generators themselves cover the case where they are all parallel.  The margin, ``1e-9`` of the terms' size
    (``|n|`` times every ``h_s |wh_s|``, plus the reach), keeps the test on the safe side of round-off: a pose it
    cannot decide is not excluded (the centre of a symmetric design, where ``c`` is 0 up to round-off).  With the geometric
    term nothing is excluded.
    """
    N, S = ss.n_poses, ss.basis.shape[1]
    if ss.hessians is not None or N == 0:
        return np.zeros(N, dtype=bool)
    lo = np.empty(S)
    hi = np.empty(S)
    for j, table in enumerate(ss.tables):
        l_, h_ = table.bounds(np.array([-ss.caps[j]]), np.array([ss.caps[j]]))[:2]
        lo[j], hi[j] = max(float(l_[0]), 0.0), float(h_[0])
    a0, a1 = ss.A[..., 0], ss.A[..., 1]
    wh = np.stack([0.5 * (a0 * a0 - a1 * a1), a0 * a1], axis=-1)  # (N, S, 2)
    wh = np.where(np.isfinite(wh), wh, 0.0)
    c = np.einsum("s,nsc->nc", 0.5 * (lo + hi), wh)
    rad = 0.5 * (hi - lo)
    normals = np.concatenate([np.stack([-wh[..., 1], wh[..., 0]], axis=-1), wh], axis=1)  # (N, 2 S, 2)
    along = np.einsum("nkc,nsc->nks", normals, wh)  # (N, 2 S, S)
    reach = np.einsum("nks,s->nk", np.abs(along), rad)
    centre = np.abs(np.einsum("nkc,nc->nk", normals, c))
    # the size of the terms of c (every |kappa_s wh_s| at its largest) along n: the round-off of n . c is below
    # 1e-15 of it; a pose where every term is tiny along n (generators all parallel to n's normal) is never
    # excluded by n on round-off alone
    size = np.linalg.norm(normals, axis=-1) * np.einsum("nsc,s->n", np.abs(wh), hi)[:, None] + reach
    finite = np.all(np.isfinite(ss.A), axis=(1, 2))
    return finite & np.any(centre > reach + 1e-9 * size, axis=1)


def _polish_isotropy(ss: SpringSpace, quantity, sign, best, best_z, poses, steps: int = 6, starts=None):
    """Levenberg-Marquardt steps from the incumbents of ``poses`` (and from ``starts``) towards an isotropic
    ``K_x``; kept where feasible and better.

    Where an isotropic stiffness is reachable the smallest anisotropy (1), and often the smallest ``lambda_max``
    and the largest ``lambda_min``, sit at it, a cone-shaped extreme: boxes about it keep bounds near the extreme
    until a centre falls within the tolerance of it, some 20 halvings per coordinate.  The residual
    ``((K11 - K22) / 2, K12) / mu`` (``mu = (K11 + K22) / 2``) vanishes exactly there, and Gauss-Newton finds it in
    a few steps; where no isotropic ``K_x`` is reachable it minimises the residual's norm, a monotone function of
    the anisotropy.  Once the incumbent is isotropic the anisotropy's minimum needs no box: every bound is at
    least 1.  Only incumbents change: the bounds never use this.

    Parameters
    ----------
    starts : (ndarray, ndarray, ndarray), optional
        More starting points ``(pose, z, score)`` (R,), (R, m), (R,): the best of all a pose's runs is kept.
    """
    poses = poses[np.isfinite(best[poses])]
    if ss.m == 0 or (poses.size == 0 and starts is None):
        return best, best_z
    rows, z, score = poses, best_z[poses], best[poses]
    if starts is not None:
        rows = np.concatenate([rows, starts[0]])
        z = np.concatenate([z, starts[1]])
        score = np.concatenate([score, starts[2]])
    if rows.size == 0:
        return best, best_z
    z, score = _isotropy_steps(ss, quantity, sign, rows, z, score, steps)
    top, index = _best(rows, score, ss.n_poses)
    better = (index >= 0) & (top > best)
    best, best_z = best.copy(), best_z.copy()
    best[better] = top[better]
    best_z[better] = z[index[better]]
    return best, best_z


def _form_vector(K, quantity, d):
    """The fixed vector ``v`` of the form ``v^T K v`` that equals the quantity at ``K`` (R, 2, 2): ``d`` for
    ``kdir``, the top eigenvector for ``lambda_max``, the bottom one for ``lambda_min``, shape (R, 2)."""
    if quantity == "kdir":
        return d
    return np.linalg.eigh(K)[1][..., -1 if quantity == "lambda-max" else 0]


def _form_value_gradient(ss: SpringSpace, rows, z, quantity, d):
    """``v^T K v`` and its gradient ``v^T (dK / dz_a) v`` at ``z`` (R, m) for the vector of :func:`_form_vector`
    there (the quantity and, where ``lambda_max`` is simple, its gradient): shapes (R,), (R, m)."""
    st = spring_state(ss, rows, z, energy=False)
    v = _form_vector(st.K, quantity, d)
    # quadratic_form: a fixed order of summation, so that a row's value does not depend on its batch
    return quadratic_form(v, st.K), quadratic_form(v[:, None, :], st.dK)


#: Newton steps of :func:`_newton_convex`: 3 left the boxes of the convex minima as 5 did (200 poses of 4R^RR and
#: 2R^R^R under (0, -5), k_d, lambda_min, lambda_max: at most 0.5% more) for some 25% less of the steps' time (16 ->
#: 12 ms for 4R^RR's k_d); 2 took up to 5% more boxes, 1 up to 3 times as many.
_NEWTON_STEPS = 3


def _newton_convex(ss: SpringSpace, quantity, best, best_z, poses, d, steps: int = _NEWTON_STEPS):
    """Newton steps from the incumbents of ``poses`` towards the minimum of ``k_d`` or an eigenvalue (where every
    spring's stiffness is convex in its torque ``k_d`` and ``lambda_max`` are convex in ``z``, and the minimum is
    interior under a load: :meth:`_FormBoxes._convex_bound` certifies it by the tangent bound at the incumbent,
    whose gradient these steps take to round-off).  The Hessian is a central difference of the exact gradient; a
    step is kept where it is feasible and lowers the value (the full step truncated by the ratio test, or a half,
    quarter or eighth of it).  Only incumbents change.  ``best`` is the score ``-f``.
    """
    def gradient(rows, z, d_rows):
        return _form_value_gradient(ss, rows, z, quantity, d_rows)[1]

    return _newton_steps(ss, quantity, best, best_z, poses, d, steps, gradient)


def _ratio_gradient(ss: SpringSpace, rows, z):
    r"""The gradient of ``t = |w| / mu`` at ``z`` (R, m), shape (R, m): ``w = ((K_11 - K_22) / 2, K_12)``, ``mu =
    (K_11 + K_22) / 2``, so ``lambda_max / lambda_min = (1 + t) / (1 - t)`` and

    .. math:: \nabla t = \frac{\hat w \cdot \nabla w}{\mu} - \frac{t}{\mu} \nabla \mu;

    NaN where ``w = 0`` (an isotropic ``K_x``, where ``t`` has no gradient).  Each row's arithmetic is its own
    (explicit sums: the same in any batch)."""
    st = spring_state(ss, rows, z, energy=False)
    K, dK = st.K, st.dK
    mu = 0.5 * (K[:, 0, 0] + K[:, 1, 1])
    w0, w1 = 0.5 * (K[:, 0, 0] - K[:, 1, 1]), K[:, 0, 1]
    n = np.hypot(w0, w1)
    with np.errstate(invalid="ignore", divide="ignore"):
        dn = (0.5 * (dK[:, :, 0, 0] - dK[:, :, 1, 1]) * (w0 / n)[:, None] + dK[:, :, 0, 1] * (w1 / n)[:, None])
        return dn / mu[:, None] - (n / (mu * mu))[:, None] * (0.5 * (dK[:, :, 0, 0] + dK[:, :, 1, 1]))


#: The anisotropy's minimum on a 2-D control space gets better incumbents before its interior search: the
#: polish's Levenberg-Marquardt steps towards isotropy start also from the point this fraction of the way from the
#: vertices' centroid to the best vertex (:func:`_isotropy_midpoints`), and Newton steps on ``t = |w| / mu`` follow
#: the edges' search (:func:`_ratio_newton`).  Measured on every 20th point of the default map of 4R^RR (geometry
#: 0.4, 0.4, 0.5; 3,745 poses): the interior search took 197,183 boxes, and 119,823 with the final minima as its
#: incumbents from the start, so the incumbents it found itself cost the rest; Newton steps alone took it to
#: 170,531, Newton and the isotropy start to 141,397 (the search had found the isotropic point of 216 poses itself,
#: at 30,476 boxes; from this fraction Levenberg-Marquardt reached 175 of them, from 0.5 164, from the centroid 3).
_ISOTROPY_START_FRACTION = 0.3
#: Newton steps on ``t``: 3 left the boxes of 200 poses of geometry A as 4 did (4R^RR 16,588 and 25,968 against 16,588
#: and 25,874 boxes without a load and under (0, -5)), 2 took 1-2% more; on the map above 8 steps as many as 4.
_RATIO_NEWTON_STEPS = 3


def _isotropy_midpoints(ss: SpringSpace, gp, gz, score, vertex, poses):
    """One more start of the polish (:func:`_polish_isotropy`) for each of ``poses``: the point
    :data:`_ISOTROPY_START_FRACTION` of the way from the centroid of its vertices to its best vertex (the seeds
    ``gp``, ``gz``, their scores ``score`` and ``vertex`` flags, as :func:`_seeds` gives them), inside the polygon
    (convex) and away from the vertex, where a Gauss-Newton step often leaves the polygon at once.

    Returns
    -------
    pose, z, score : ndarray, shapes (R,), (R, m), (R,)
    """
    N = ss.n_poses
    want = np.zeros(N, dtype=bool)
    want[poses] = True
    rows = np.flatnonzero(vertex & want[gp])
    vp, vz = gp[rows], gz[rows]
    count = np.bincount(vp, minlength=N)
    centroid = np.zeros((N, ss.m))
    for a in range(ss.m):  # per pose, in the vertices' order: the same sums in any batch
        centroid[:, a] = np.bincount(vp, weights=vz[:, a], minlength=N)
    centroid /= np.maximum(count, 1)[:, None]
    _, index = _best(vp, score[rows], N)
    p = np.flatnonzero(index >= 0)
    z = centroid[p] + _ISOTROPY_START_FRACTION * (vz[index[p]] - centroid[p])
    K = spring_state(ss, p, z, energy=False, derivatives=False).K
    val = -quantity_values(K, "anisotropy")
    val = np.where(ss.feasible(p, z, 1e-12) & ~np.isnan(val), val, -np.inf)
    return p, z, val


def _ratio_newton(ss: SpringSpace, best, best_z, tol: float):
    """Newton steps on ``t = |w| / mu`` from the incumbents of the anisotropy's minimum (``best`` the score ``-r``)
    that are not isotropic to the tolerance ``tol`` (:func:`_newton_steps`; inside the polygon ``t`` is smooth
    away from isotropy), before the interior search.  An incumbent on the boundary from which ``t`` decreases only
    outwards (the edges' minimum, a vertex) is left out at the price of one gradient: there the steps end at once
    (the ratio test cuts a step that leaves the polygon to 0; 2R^R^R, 200 poses: 194 stepped for 1 better
    incumbent).  Only incumbents change (each a feasible point's exact value): the bounds never read them, and the
    search prunes against them.
    """
    poses = np.flatnonzero(np.isfinite(best) & (-best > 1.0 + tol) & np.all(np.isfinite(best_z), axis=1))
    z = best_z[poses]
    descent = -_ratio_gradient(ss, poses, z)
    t = ss.torques(poses, z)
    dt = np.einsum("rsm,rm->rs", ss.basis[poses], descent)
    active = np.abs(t) >= ss.caps * (1.0 - 1e-9)
    blocked = np.any(active & (t * dt > 0.0), axis=1) | ~np.all(np.isfinite(descent), axis=1)
    poses = poses[~blocked]

    def gradient(rows, z, d_rows):
        return _ratio_gradient(ss, rows, z)

    return _newton_steps(ss, "anisotropy", best, best_z, poses, None, _RATIO_NEWTON_STEPS, gradient)


def _newton_steps(ss: SpringSpace, quantity, best, best_z, poses, d, steps: int, gradient):
    """Newton steps from the incumbents of ``poses`` towards a smooth minimum of ``quantity``
    (:func:`_newton_convex`, :func:`_ratio_newton`); ``gradient(rows, z, d_rows)`` (R, m) is the gradient of
    the quantity or of a monotone function of it.  The Hessian is a central difference of it, shifted where it is
    not positive definite (Levenberg-Marquardt); a step is kept where it is feasible and scores better (the full
    step truncated by the ratio test, or a half, quarter or eighth of it).  Only incumbents change.  ``best`` is
    the score ``-f``.
    """
    poses = poses[np.isfinite(best[poses]) & np.all(np.isfinite(best_z[poses]), axis=1)]
    m = ss.m
    if poses.size == 0 or m == 0:
        return best, best_z
    centre, half = initial_box(ss)
    h = 1e-6 * np.max(half[poses], axis=1)  # (R,): well above the gradient's round-off, well below its scale
    z = best_z[poses].copy()
    score = best[poses].copy()
    dd = None if d is None else d[poses]
    act = np.arange(poses.size)
    fractions = np.array([1.0, 0.5, 0.25, 0.125])
    for _ in range(steps):
        if act.size == 0:
            break
        p_act, z_act = poses[act], z[act]
        R = act.size
        d_act = None if dd is None else dd[act]
        # the gradient at z and at z +- h e_a (the Hessian's central differences) in one evaluation: rows
        # (1 + 2 m) R, the point first, then +h e_a and -h e_a for every a
        E = np.eye(m)[None] * h[act][:, None, None]  # (R, m, m)
        pts = np.concatenate([z_act[:, None, :], z_act[:, None, :] + E, z_act[:, None, :] - E], axis=1)  # (R, 1+2m, m)
        pr = np.repeat(p_act, 1 + 2 * m)
        pts = pts.reshape(-1, m)
        inside = ss.feasible(pr, pts, 0.0).reshape(R, 1 + 2 * m).all(axis=1)
        pts = np.where(np.repeat(inside, 1 + 2 * m)[:, None], pts, np.repeat(z_act, 1 + 2 * m, axis=0))
        G = gradient(pr, pts, None if d_act is None else np.repeat(d_act, 1 + 2 * m, axis=0))
        G = G.reshape(R, 1 + 2 * m, m)
        g = G[:, 0]
        H = (G[:, 1:1 + m] - G[:, 1 + m:]) / (2.0 * h[act][:, None, None])  # (R, m, m): row a is d g / d z_a
        H = 0.5 * (H + np.swapaxes(H, 1, 2))
        ok = inside & np.all(np.isfinite(H), axis=(1, 2)) & np.all(np.isfinite(g), axis=1)
        # a descent direction: where H is not positive definite (the incumbent outside the convex range), shifted
        # until it is (Levenberg-Marquardt), so that the step still goes downhill
        ev = np.linalg.eigvalsh(np.where(ok[:, None, None], H, np.eye(m)))
        shift = np.where(ev[:, 0] > 0, 0.0, np.abs(ev[:, 0]) + 1e-3 * np.abs(ev[:, -1]) + 1e-300)
        H = H + shift[:, None, None] * np.eye(m)
        step = np.zeros_like(z_act)
        if np.any(ok):
            step[ok] = -np.linalg.solve(H[ok], g[ok][..., None])[..., 0]
        cand, top = _best_fraction(ss, quantity, -1.0, p_act, z_act, step, ok, fractions, d_act)
        # a step that gains less than 1e-15 of the value is round-off: the row has converged
        better = top > score[act] + 1e-15 * np.abs(score[act])
        taken = act[better]
        z[taken] = cand[better]
        score[taken] = top[better]
        act = taken
    best, best_z = best.copy(), best_z.copy()
    best[poses], best_z[poses] = score, z
    return best, best_z


#: The minima bounded through the convexity of ``v^T K v`` in ``z`` where every spring's stiffness is convex in
#: its torque (:meth:`_FormBoxes._convex_bound`, SPEC section 11), and polished by Newton steps.
_CONVEX_EXTREMES = (("kdir", "min"), ("lambda-max", "min"), ("lambda-min", "min"))
#: The smallest control dimension that takes them: a 1-D search ends in some 30 cheap boxes per pose, and the
#: Newton steps and tangent bounds cost more than the boxes they save (3R^RR under (0, -5), 40 poses: k_d 155 us
#: per pose without them, 232 us with them, from a quarter of the boxes)
_CONVEX_MIN_DIMENSION = 2


class _FormBoxes:
    """One batch of faces as the driver's problem: :meth:`FormProblem.form_bounds` in the driver's terms.

    A box whose gradient enclosure excludes 0 holds no critical point of the quantity along the face (SPEC
    section 11, "faces and critical points"): it is dropped (``keep`` False), its feasible centre still a
    candidate (a face point of ``BoxBounds.extra``).  The quantity's values need no definiteness (``+inf`` is
    the anisotropy of a ``K_x`` that is not positive definite): ``geometric`` is False for the driver.  The
    anisotropy (both extremes) and ``lambda_min``'s minimum pass every box's threshold (its pose's incumbent,
    which the driver sets before each level, beyond it by the tolerance) to the kernel as its ``target`` (SPEC
    section 11, "Quadratic models").
    """

    geometric = False
    log_convex = None
    log_convex_reach = None

    def __init__(self, space: SpringSpace, quantity, directions, sense, forms=None, tol: float = 0.0,
                 rtol: float | None = None):
        self.forms = FormProblem(space) if forms is None else forms
        self.space = space
        self.quantity = quantity
        self.directions = directions
        self.sense = sense
        self.incumbent = None  # the driver's: every problem's incumbent score before a level's boxes
        # the anisotropy tells the kernel where the driver will drop a box (tol + rtol |incumbent| beyond it,
        # update_level's margin), past which its bounds need no sharpening
        self.margins = None
        if rtol is not None and (quantity == "anisotropy" or (quantity, sense) == ("lambda-min", "min")):
            self.margins = (tol, rtol)
        if (quantity, sense) in _CONVEX_EXTREMES and space.hessians is None and space.m >= _CONVEX_MIN_DIMENSION:
            # k_j convex on |tau_j| <= cap_j (ln k_j is: EvenFunctionTable.log_convex_cap); the driver then passes
            # the incumbents (anchor) and cuts the box that holds one into a convex box about it and slabs
            cap = np.array([t.log_convex_cap for t in space.tables], dtype=float)
            if np.any(cap > 0):
                self.log_convex = cap
                self.log_convex_reach = cap  # the even extension only: no one-signed reach
                self.basis = self.forms.basis
                self.tau0 = self.forms.tau0

    def boxes(self, pose, lo, hi, anchor=None):
        d = None if self.directions is None else self.directions[pose]
        # a box whose gradient enclosure excludes 0 is dropped whatever its bounds: the kernel leaves them out
        target = None
        if self.margins is not None and self.incumbent is not None:
            sign = 1.0 if self.sense == "max" else -1.0
            best = sign * self.incumbent[pose]  # the score is sign * f
            tol, rtol = self.margins
            with np.errstate(invalid="ignore"):
                target = np.where(np.isfinite(best), best + sign * (tol + rtol * np.abs(best)), np.nan)
        st, f_lo, f_hi, f_c, grad = self.forms.form_bounds(pose, lo, hi, self.quantity, d, gradient=True,
                                                           sense=self.sense, skip_dropped=True, target=target)
        keep, c = st["keep"], st["c"]
        if self.log_convex is not None and anchor is not None:
            f_lo = self._convex_bound(pose, anchor, st, f_lo, d)
        critical = ~np.any((grad[0] > 0) | (grad[1] < 0), axis=1)  # 0 may lie in the gradient's enclosure
        valued = ~np.isnan(f_c)
        rows = np.flatnonzero(keep & st["feas"] & valued & ~critical)
        extra = FacePoints(rows, c[rows], f_c[rows])
        return BoxBounds(keep & critical, f_lo, f_hi, c, f_c, st["feas"], valued, np.zeros(pose.size, dtype=bool),
                         st["lo"], st["hi"], (f_c, f_c), extra)

    def _convex_bound(self, pose, anchor, st, f_lo, d):
        r"""Lower bounds of ``k_d`` or an eigenvalue on the boxes where every ``|t_s|`` stays within the range on
        which ``kappa_s`` is convex: there ``q_v(z) = v^T K(z) v = sum_s kappa_s(t_s(z)) (a_s . v)^2`` is convex in
        ``z`` for every fixed ``v`` (non-negative weights, convex functions of affine torques), and ``k_d = q_d``,
        ``lambda_max >= q_v`` with equality at the point where ``v`` is the top eigenvector.  So at a point ``a``
        of the box, with ``v`` chosen there, ``f(z) >= q_v(a) + grad q_v(a) . (z - a)`` on the box, and its
        minimum over the box is a lower bound; ``lambda_min`` is bounded by the least eigenvalue of the tangent
        matrix ``K(a) + dK(a)(z - a)`` (concave in ``z``) at the box's corners.  ``a`` is the point of the box
        nearest to the pose's incumbent (the incumbent itself when the box holds it: the bound is then the
        incumbent's value up to its gradient's residual, which Newton steps take to round-off), or the centre
        where there is none.  The values and slopes at ``a`` are the tables' enclosures, their widths subtracted
        (:func:`~._form_kernels.form_tangent_bounds`, compiled: the exact laws' values at every box, in NumPy,
        had cost a third of ``lambda_min``'s loaded search)."""
        bound = self.forms.tangent_bounds(pose, st["lo"], st["hi"], st["keep"], anchor, self.quantity, d,
                                          self.log_convex)
        return np.where(np.isfinite(bound), np.fmax(f_lo, bound), f_lo)


class FormQuantity:
    """A control quantity over the faces of a spring space, as the search driver's quantity
    (:class:`~vsmlab.analysis.certified._driver.LndetQuantity` says what one provides).

    Parameters
    ----------
    space : SpringSpace
        The faces (its poses), each over its own coordinates ``v``.
    quantity : str
        One of :data:`DIRECTIONAL_QUANTITIES`.
    directions : ndarray, shape (F, 2), or None
        Every face's direction (``kdir``).
    forms : FormProblem, optional
        The box arithmetic over ``space``, when it is built already (both senses' searches share it).
    """

    #: Levels after which the driver asks for better incumbents: none.  The anisotropy's minimum, the one extreme
    #: that took them (towards an isotropic ``K_x``, at levels 4, 10 and 16 until its incumbents came from
    #: :func:`_isotropy_midpoints` and :func:`_ratio_newton` before the interior search), now saves no more than 0.5%
    #: of its boxes with them on 200 poses of 4R^RR and none on 2R^R^R (4% on the map of 4R^RR, where they cost
    #: as much time as they save), for 3.8 ms of 2R^R^R's 97 ms.
    polish_levels = ()
    #: ``+inf`` is a value: the anisotropy of a ``K_x`` that is not positive definite.
    infinite_values = True
    #: The driver's vertex witnesses read ``ln det``'s point values: not these quantities'.
    vertex_witnesses = False

    def __init__(self, space: SpringSpace, quantity, directions, forms=None, rtol: float | None = None):
        self.space = space
        self.quantity = quantity
        self.directions = directions
        self.forms = forms
        self.rtol = rtol

    def take(self, index):
        return FormQuantity(self.space.subset(index), self.quantity,
                            None if self.directions is None else self.directions[index], rtol=self.rtol)

    def problem(self, A, basis, tau0, caps, tables, hessians, *, sense, interior_only, tol):
        return _FormBoxes(self.space, self.quantity, self.directions, sense, self.forms, tol=tol, rtol=self.rtol)

    def split_at(self, sense, interior_only):
        # as for ln det (LndetQuantity.split_at): a critical point at the centre of a face's initial box (a smooth
        # interior extreme near the least-norm torques, as under a load) falls inside one box when the cut is off
        # centre, not on the sides of 2^k boxes each then refined to the tolerance.  Measured on 200 workspace poses
        # of 4R^RR and 2R^R^R under (0, -5): 7% fewer boxes for kdir and the eigenvalues at 0.45 (1% more
        # without the load); the anisotropy's extremes (isotropic points, ridges) are not centred, and 0.45 costs
        # it 2-5% more boxes, so it keeps 0.5
        return 0.5 if self.quantity == "anisotropy" else 0.45

    def polish(self, prob, sense, best, best_u, scale, live):
        return best, best_u  # never asked (polish_levels is empty): the incumbents are polished before the search


#: The extremes that an isotropic ``K_x`` may hold (:func:`_polish_isotropy`).
_ISOTROPIC_EXTREMES = (("anisotropy", "min"), ("lambda-max", "min"), ("lambda-min", "max"))
#: The smallest dimension of a search whose incumbents are polished towards isotropy: on a segment an isotropic
#: ``K_x`` is one point, which the boxes close in on (halving the segment) as fast, and the polish's steps were
#: pure cost (3R^RR, 400 poses each of geometries A and B, with and without (0, -5): the anisotropy 623 -> 369 ms,
#: lambda_max 82 -> 79, lambda_min 85 -> 79 ms under the load; the minima no more than 1.9e-7 relative above the
#: polished ones, within the certificate's 1e-6).
_POLISH_MIN_DIMENSION = 2


def _face_search(f: _Faces, n, quantity, sense, d, tol, levels, cap, best, best_z):
    """The search over the ``k``-faces ``f`` (``k >= 1``) of ``n`` poses, on the driver
    (:func:`~vsmlab.analysis.certified._driver.branch_and_bound`), each pose's faces one group sharing its
    incumbent.

    A box is dropped when the quantity has no critical point in it: where the enclosure of its gradient along
    the face excludes 0 in some coordinate, an extreme of the quantity over the face's points in the box lies on
    the face's relative boundary, which the lower-dimensional faces hold (SPEC section 11).  The others are
    dropped once their bound cannot beat the incumbent by more than ``tol`` (relative), or halved.

    Returns
    -------
    best, best_z : ndarray, shape (n,), (n, m)
        The incumbents (score ``sign * f``, ``-inf``: none) and their control vectors, updated.
    settled : ndarray, shape (n,)
        The largest optimistic score of the faces' boxes dropped within the tolerance or left open.
    open_ : ndarray of bool, shape (n,)
        The pose's budget (``levels`` halvings, ``cap`` live boxes per face) ran out: its bound is not certified.
    feasible : ndarray of bool, shape (n,)
        A feasible centre was met.
    boxes : int
        Boxes bounded.
    """
    space = f.space
    F = space.n_poses
    C = F // n  # every pose has the same faces (_faces)
    sign = 1.0 if sense == "max" else -1.0
    seed = np.where(best > -np.inf, sign * best, np.nan)[f.owner]  # values (NaN: none), off the face: no point
    # the interior (k = m: v = z) knows the seeds' points too, so that its polish and convexity bound start there
    interior = f.T.shape[1] == f.T.shape[2]
    seed_v = best_z[f.owner] if interior else np.full((F, space.m), np.nan)
    seed_v = np.where(np.isnan(seed)[:, None], np.nan, seed_v)
    floor = None
    if interior and _mirror_symmetric(space):
        # the interior of a mirror-symmetric polytope: f(-z) = f(z) and P = -P, so its half z_0 >= 0 holds every
        # value (a point with z_0 < 0 has its mirror in it); the initial box is centred on z = 0 (no load)
        floor = np.full((F, space.m), -np.inf)
        floor[:, 0] = 0.0
    res = branch_and_bound(space.A, space.basis, space.offset, space.caps, space.tables, sense=sense,
                           hessians=space.hessians, tol=0.0, rtol=tol, levels=levels, interior_only=True,
                           incumbent=(seed, seed_v), group_size=C, max_live_per_pose=cap, floor=floor,
                           quantity=FormQuantity(space, quantity, None if d is None else d[f.owner], f.forms,
                                                 rtol=tol))
    score = np.where(res.feasible & ~np.isnan(res.value), sign * res.value, -np.inf).reshape(n, C)
    j = np.argmax(score, axis=1)
    at = np.arange(n)
    top = score[at, j]
    better = top > best  # a point of a face beat the seed: its own, on the face
    if np.any(better):
        face = at[better] * C + j[better]
        best_z = best_z.copy()
        best_z[better] = f.z(face, res.u[face])
        best = np.where(better, top, best)
    with np.errstate(invalid="ignore"):
        settled = np.max(np.where(res.feasible, sign * res.bound, -np.inf).reshape(n, C), axis=1)
    open_ = ~np.all(res.certified.reshape(n, C), axis=1)
    feasible = np.any(res.feasible.reshape(n, C), axis=1)
    return best, best_z, settled, open_, feasible, res.boxes


#: Live intervals per pose of the chord search before the pose goes to the boxes instead: a pose's segments hold
#: some 4-400 intervals in all (200 poses of 3R^RR, 4R^RR and 2R^R^R, with and without (0, -5)), a quantity flat
#: along them thousands (make verify's two such poses ran out of 8192).
_CHORD_LIVE_PER_POSE = 512
#: The quantities whose 1-D faces take the chord search (:func:`_chord_face_search`).
_CHORD_QUANTITIES = ("kdir", "lambda-max", "lambda-min", "anisotropy")


def _chord_applies(f: _Faces, quantity) -> bool:
    """Whether the segments ``f`` (1-faces) are searched by chords: a control quantity, no geometric term, and
    every spring's table with a curvature enclosure (a closed-form law: ``EvenFunctionTable.smooth``) and no kink at
    ``t = 0`` (``kappa'(0+) = 0``), so that ``F`` is ``C^1`` along every segment with a bounded ``F''``."""
    sp = f.space
    return (quantity in _CHORD_QUANTITIES and sp is not None and f.T.shape[2] == 1 and sp.hessians is None
            and all(t.smooth and t.slopes[0] == 0.0 for t in sp.tables))


def _chord_face_search(f: _Faces, n, quantity, sense, d, tol, levels, cap, best, best_z):
    """:func:`_face_search` for segments (1-faces) by chords (:func:`~._chord_kernels.chord_face_search`, SPEC
    section 11): the same results' meaning, each pose's segments sharing its incumbent; a pose whose chords run
    out of their budget is searched again by :func:`_face_search` from the incumbents they found."""
    from ._chord_kernels import QUANTITY_CODES as CODES, chord_face_search
    from ._kernels import pack_tables
    space = f.space
    F = space.n_poses
    C = F // n
    sign = 1.0 if sense == "max" else -1.0
    a0, a1 = space.A[..., 0], space.A[..., 1]
    WE = np.ascontiguousarray(np.stack([0.5 * (a0 * a0 - a1 * a1), a0 * a1, 0.5 * (a0 * a0 + a1 * a1)], axis=-1))
    if quantity == "kdir":
        dd = d[f.owner]
        cw = np.ascontiguousarray((a0 * dd[:, None, 0] + a1 * dd[:, None, 1]) ** 2)
    else:
        cw = np.zeros((1, 1))
    interior = f.T.shape[1] == 1  # a 1-D control space: its interior is the segment
    floor0 = bool(interior and _mirror_symmetric(space))
    basis = np.ascontiguousarray(space.basis[..., 0])
    offset = np.ascontiguousarray(space.offset)
    out = best.copy()
    best_face = np.empty(n, dtype=np.int64)
    best_v = np.empty(n)
    settled = np.empty(n)
    open_ = np.empty(n, dtype=np.bool_)
    feasible = np.empty(n, dtype=np.bool_)
    counts = np.empty(n, dtype=np.int64)
    chord_face_search(int(C), np.ascontiguousarray(f.valid), offset, basis, np.ascontiguousarray(space.caps, dtype=float),
                      WE, cw, CODES[quantity], sign, floor0, pack_tables(space.tables).arrays, float(tol), int(levels),
                      int(min(cap, _CHORD_LIVE_PER_POSE)), out, best_face, best_v, settled, open_, feasible, counts)
    z = best_z.copy()
    new = best_face >= 0
    if np.any(new):
        fi = best_face[new]
        z[new] = f.z0[fi] + f.T[fi, :, 0] * best_v[new][:, None]
    boxes = int(counts.sum())
    # a pose whose chords ran out of budget (a quantity nearly flat along its segments, whose curvature the chords'
    # sag does not see cancel: make verify's 2 of 680,000 poses) is searched by the boxes, whose centred forms
    # shrink with the gradient; with the chords' incumbents (feasible points), so that it is certified as before
    again = np.flatnonzero(open_)
    if again.size:
        rows = (again[:, None] * C + np.arange(C)[None, :]).ravel()
        sub = _Faces(space.subset(rows), np.repeat(np.arange(again.size), C), f.z0[rows], f.T[rows], f.valid[rows])
        b2, z2, s2, o2, f2, n2 = _face_search(sub, again.size, quantity, sense, None if d is None else d[again], tol,
                                              levels, cap, out[again], z[again])
        out[again], z[again], settled[again], open_[again] = b2, z2, s2, o2
        feasible[again] |= f2
        boxes += n2
    return out, z, settled, open_, feasible, boxes


def _seeds(ss: SpringSpace, vertices: _Faces, quantity, d, segment=None):
    """The seeds of both extremes of every pose of ``ss``: a grid over its box and its polytope's vertices (the
    feasible 0-faces ``vertices``), with the quantity's exact values there (one evaluation serves both senses).
    Where the minimum is at ``z = 0`` and the maximum on the boundary (:func:`_maximum_on_boundary`) the grid is
    ``z = 0`` alone: its other points can be neither extreme, and they started no search better (4R^RR and
    2R^R^R without a load, 40 poses: the same boxes for ``k_d`` and the eigenvalues with and without them, whose
    evaluation was a sixth of ``lambda_min``'s time).  A 1-D space whose segment (``segment``, its 1-faces) the
    chords search has no grid either: that search evaluates the segment's ends and midpoints itself, and the grid's
    five points saved it at most 0.3% of its intervals (3R^RR, 200 poses of geometry A: the same intervals for the
    anisotropy without a load and ``k_d`` under (0, -5), 0.1-0.3% more for the others under it; the four ranges
    0-15% faster under the load, ``k_d``'s most).

    Returns
    -------
    pose : ndarray of int, shape (R,)
        Grouped by pose.
    z : ndarray, shape (R, m)
    value : ndarray, shape (R,)
        The quantity at ``z`` (NaN where it has none).
    vertex : ndarray of bool, shape (R,)
        The seeds that are vertices.
    """
    if _maximum_on_boundary(ss, quantity, "max"):
        gp, gz = np.arange(ss.n_poses), np.zeros((ss.n_poses, ss.m))  # feasible: every torque is 0 there
    elif ss.m == 1 and segment is not None and _CHORDS and _chord_applies(segment, quantity):
        gp, gz = np.zeros(0, dtype=np.intp), np.zeros((0, 1))
    else:
        gp, gz = grid_points(ss, _SEED_POINTS, vertices=False)  # the vertices come from the 0-faces
    vp, vz = _vertex_points(ss, vertices)
    order = np.argsort(np.concatenate([gp, vp]), kind="stable")
    vertex = (order >= gp.size)
    gp, gz = np.concatenate([gp, vp])[order], np.concatenate([gz, vz])[order]
    if gp.size == 0:
        return gp, gz, np.zeros(0), vertex
    K = spring_state(ss, gp, gz, energy=False, derivatives=False).K
    return gp, gz, quantity_values(K, quantity, None if d is None else d[gp]), vertex


def _mirror_symmetric(ss: SpringSpace) -> bool:
    """Whether ``K(-z) = K(z)`` at every pose: with no load and no geometric term every spring torque is linear in
    ``z`` (``t(-z) = -t(z)``) and every joint stiffness is even in its torque (the tables are functions of
    ``|t|``), so every quantity is even in ``z`` and the polytope ``P = -P``: a face ``F`` and its mirror ``-F``
    (every active spring at the opposite capacity) hold the same values, and only one of each pair is searched
    (SPEC section 11)."""
    return ss.hessians is None and ss.m > 0 and bool(np.all(ss.offset == 0.0))


def _maximum_on_boundary(ss: SpringSpace, quantity, sense) -> bool:
    r"""Whether the maximum of ``k_d`` or an eigenvalue lies on the boundary of the feasible polytope, so that the
    interior (the ``m``-face) needs no search: with no load and no geometric term every spring torque is linear
    in ``z`` (``t(0) = 0``), and with stiffening laws (``SpringLaw.is_stiffening``, the exact path's condition for
    ``ln det``) ``kappa_s(alpha t) >= kappa_s(t)`` for ``alpha >= 1``; for ``z`` inside ``P`` the point
    ``alpha* z`` on its boundary (``alpha* > 1``, ``P`` bounded) has ``K(alpha* z) - K(z) = sum_s (kappa_s(alpha* t_s)
    - kappa_s(t_s)) a_s a_s^T >= 0`` (Loewner), and ``k_d``, ``lambda_min`` and ``lambda_max`` are
    Loewner-monotone (SPEC section 11).  The anisotropy is not."""
    return (sense == "max" and quantity != "anisotropy" and _mirror_symmetric(ss)
            and all(law.is_stiffening for law in ss.laws))


def _minimum_at_zero(ss: SpringSpace, quantity, sense) -> bool:
    """Whether the minimum of ``k_d`` or an eigenvalue is at ``z = 0``: under the conditions of
    :func:`_maximum_on_boundary` every ``kappa_s(t_s) >= kappa_s(0)``, so ``K(z) >= K(0)`` (Loewner) on all of
    ``P``.  ``z = 0`` is one of the seeds under those conditions (:func:`_seeds`), evaluated exactly."""
    return sense == "min" and _maximum_on_boundary(ss, quantity, "max")


def _extreme(ss: SpringSpace, faces, seeds, quantity, sense, d, tol, levels, cap):
    """The certified extreme of every pose of ``ss``: over its seeds (:func:`_seeds`, exact values: the vertices
    among them) and then the critical points of its faces of every dimension, up to the interior, each pose's
    incumbent carried along.

    Returns
    -------
    best_z : ndarray, shape (N, m)
    bound : ndarray, shape (N,)
    feasible, certified : ndarray of bool, shape (N,)
    boxes : int
    """
    N, m = ss.n_poses, ss.m
    sign = 1.0 if sense == "max" else -1.0
    best = np.full(N, -np.inf)
    best_z = np.full((N, m), np.nan)
    gp, gz, values, vertex = seeds
    if gp.size:
        score = sign * values
        score = np.where(np.isnan(score), -np.inf, score)
        best, index = _best(gp, score, N)
        found = index >= 0
        best_z[found] = gz[index[found]]
        # a pose whose every seed scores -inf (a minimum of the anisotropy where no K_x is positive definite:
        # +inf everywhere) still has a witness: its first feasible seed
        lost = ~found & (np.bincount(gp, minlength=N) > 0)
        if np.any(lost):
            first = np.searchsorted(gp, np.flatnonzero(lost))
            best_z[lost] = gz[first]
    feasible = np.zeros(N, dtype=bool)
    feasible[gp] = True
    settled = np.full(N, -np.inf)
    open_ = np.zeros(N, dtype=bool)
    boxes = 0
    at_zero = _minimum_at_zero(ss, quantity, sense)
    if at_zero:
        top = 0  # the seeds hold z = 0, the minimum: nothing to polish or search
    elif _maximum_on_boundary(ss, quantity, sense):
        top = m - 1
    else:
        top = m
    # an isotropic K_x is an interior point: where the extreme lies on the boundary (top < m) the polish does not
    # reach it (4R^RR and 2R^R^R without a load, lambda_min's maximum, 40 poses: 680 and 636 edge boxes with or
    # without it, 2.0 and 1.4 ms more with it; 3R^RR: its vertices are the whole boundary, the seeds)
    if (quantity, sense) in _ISOTROPIC_EXTREMES and not at_zero and top == m and m >= _POLISH_MIN_DIMENSION:
        starts = None
        if gp.size and quantity == "anisotropy" and m >= 2:
            # the next best seeds of every pose start runs too: from the best alone (often a vertex, where the
            # step leaves the polytope at once) Gauss-Newton misses most isotropic points (4R^RR: 10 of 40 poses)
            order = np.lexsort((-score, gp))
            rank = np.arange(gp.size) - np.searchsorted(gp[order], gp[order])
            pick = order[(rank >= 1) & (rank < _POLISH_STARTS) & np.isfinite(score[order])]
            starts = (gp[pick], gz[pick], score[pick])
        # only the poses that may reach an isotropic K_x (isotropy_excluded): elsewhere the steps go towards the
        # least anisotropy, an incumbent that saved the anisotropy's minimum 1-6% of its boxes but cost more time
        # than that (200 poses of geometry A, no load / (0, -5), best of 5: 4R^RR 198 -> 188 / 272 -> 267 ms,
        # 2R^R^R 148 -> 130 / 200 -> 186 ms), and the eigenvalues' extremes not a box (the same counts)
        out = isotropy_excluded(ss)
        poses = np.flatnonzero(~out)
        if starts is not None:
            keep = ~out[starts[0]]
            starts = tuple(a[keep] for a in starts)
            if m == 2:
                # and from inside the polygon, where no seed is isotropic to the tolerance
                more = _isotropy_midpoints(ss, gp, gz, score, vertex, poses[-best[poses] > 1.0 + tol])
                starts = tuple(np.concatenate([a, b]) for a, b in zip(starts, more))
        best, best_z = _polish_isotropy(ss, quantity, sign, best, best_z, poses, starts=starts)
    if (quantity, sense) in _CONVEX_EXTREMES and m >= _CONVEX_MIN_DIMENSION and not at_zero:
        best, best_z = _newton_convex(ss, quantity, best, best_z, np.arange(N), d)
    for k in range(1, top + 1):
        if k == m == 2 and (quantity, sense) == ("anisotropy", "min"):
            best, best_z = _ratio_newton(ss, best, best_z, tol)  # after the edges' search: its minima are incumbents
        search = _chord_face_search if k == 1 and _CHORDS and _chord_applies(faces[k], quantity) else _face_search
        best, best_z, s_k, o_k, feas_k, b_k = search(faces[k], N, quantity, sense, d, tol, levels, cap, best, best_z)
        settled = np.maximum(settled, s_k)
        open_ |= o_k
        feasible |= feas_k
        boxes += b_k
    bound = sign * np.maximum(settled, best)
    return best_z, bound, feasible, ~open_, boxes


def directional_range(config: Configuration, quantity: str = "kdir", *, direction=None, load=None,
                      space: str = "consistent", geometric: bool = False, tol: float = DEFAULT_RTOL,
                      levels: int | None = None, max_boxes: int = _MAX_BOXES, progress=None,
                      workers: int = 1) -> DirectionalRange:
    r"""Certified minimum and maximum of a directional stiffness quantity over the preload at every pose.

    The search runs over the preload and every VIA's co-contraction (SPEC section 11), subject to every
    spring within ``|gamma| <= gamma_max``.  For a platform (3-DOF poses ``x, y, phi``) the quantities are those of
    ``K' = D K_X D``, ``D = diag(1, 1, 1/L)`` with the characteristic length ``L``, ``k_d`` along
    ``(cos a, sin a, 0)``, by an uncompiled branch and bound in this process (SPEC section 12; ``workers`` and
    ``max_boxes`` do not apply); the reported ``K`` is ``K_X`` itself, 3x3.

    Parameters
    ----------
    config : Configuration
        Poses (those that are not ``config.valid`` get NaN).
    quantity : {"kdir", "lambda-min", "lambda-max", "anisotropy"}, optional
        ``k_d = d^T K_x d`` (default), an eigenvalue of ``K_x``, or ``lambda_max / lambda_min``.
    direction : float or array-like, shape (N,)
        For ``kdir``: the direction ``d = (cos a, sin a)``, ``a`` in degrees from the x axis; one for all
        poses or one per pose.
    load : array-like, shape (2,), optional
        End-effector load (a platform's ``(fx, fy[, mz])``).
    space : {"consistent", "paper"}, optional
    geometric : bool, optional
        Include the geometric term.
    tol : float, optional
        Relative gap at which a pose stops (default :data:`DEFAULT_RTOL`).
    levels : int, optional
        Halvings per pose (default 40 per control coordinate).
    max_boxes : int, optional
        Live boxes per batch.
    progress : callable, optional
        ``progress(done, total, what)``, called as chunks of poses finish (``what`` is
        ``"directional poses"``, ``total`` the valid poses).
    workers : int, optional
        Forked worker processes that share the poses (default 1: this process alone).  Every pose's search is
        its own, budget included, so the result is the same, bit for bit, for any count; where processes cannot
        be forked (not Linux), or there are too few poses to share, this process computes them all.  From a
        program whose other threads hold locks (a server), keep 1.

    Returns
    -------
    DirectionalRange

    Raises
    ------
    OptionError
        For an unknown quantity, a missing or superfluous ``direction``, a bad ``tol`` or ``workers``.
    InputError
        For a NaN direction or a bad load.

    Examples
    --------
    >>> import numpy as np
    >>> import vsmlab
    >>> from vsmlab.analysis import directional_range
    >>> cfg = vsmlab.configure(vsmlab.design("3R^RR"), [[0.0, 0.0]], (1, 1, 1))
    >>> rng = directional_range(cfg, "kdir", direction=0.0)
    >>> print(np.round(rng.minimum.value, 3), np.round(rng.maximum.value, 3), rng.certified)
    [32.] [157.496] [ True]
    """
    if quantity not in DIRECTIONAL_QUANTITIES:
        raise OptionError(f"unknown directional quantity {quantity!r}; allowed: {', '.join(DIRECTIONAL_QUANTITIES)}")
    if isinstance(tol, bool) or not isinstance(tol, (int, float)) or not (0 < tol < 1):
        raise OptionError(f"tol={tol!r} must be a number in (0, 1): the certificate's relative gap")
    if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or workers < 1:
        raise OptionError(f"workers={workers!r} must be a positive integer: the worker processes")
    progress = check_progress(progress)
    N = config.n_poses
    if quantity == "kdir":
        if direction is None:
            raise OptionError("kdir needs a direction (degrees from the x axis)")
        ang = np.broadcast_to(check_direction(direction), (N,)).astype(float)
        dvec = unit_direction(ang)
    else:
        if direction is not None:
            raise OptionError(f"{quantity} takes no direction (only kdir does)")
        ang, dvec = None, None
    if config.A.shape[-1] == 3:
        # a platform: its 3x3 K_X scaled by the characteristic length (SPEC section 12), searched in this
        # process by its own branch and bound (the compiled forms are those of a 2x2 K_x)
        return _platform_range(config, quantity, ang, load=load, space=space, geometric=geometric, tol=tol,
                               levels=levels, progress=progress)
    if workers > 1:
        pooled = _in_processes(config, int(workers), progress, ang, quantity=quantity, load=load,
                               space=space, geometric=geometric, tol=tol, levels=levels, max_boxes=max_boxes)
        if pooled is not None:
            return pooled
    valid = config.valid
    ss = spring_space(config.subset(valid), space=space, load=load, geometric=geometric)
    n = ss.n_poses
    m = ss.m
    levels = DEFAULT_LEVELS * max(m, 1) if levels is None else int(levels)
    dsub = None if dvec is None else dvec[valid]
    searched = {"min": [], "max": []}
    if m > 0:
        # chunks of poses (memory only: every pose's search is its own, budget included); the faces of a chunk
        # serve both extremes
        chunk = max(1, int(max_boxes // (16 * 2 ** m)))
        for i in range(0, n, chunk):
            sub = ss.subset(slice(i, i + chunk))
            mirror = _mirror_symmetric(sub)
            faces = [_faces(sub, k, mirror=mirror and 0 < k < m) for k in range(m + 1)]
            dchunk = None if dsub is None else dsub[i:i + chunk]
            seeds = _seeds(sub, faces[0], quantity, dchunk, faces[1] if m == 1 else None)
            for sense in ("min", "max"):
                searched[sense].append(_extreme(sub, faces, seeds, quantity, sense, dchunk, tol, levels,
                                                _MAX_LIVE_PER_POSE))
            report_progress(progress, min(i + chunk, n), n, "directional poses")
    parts = _search_parts(ss, searched)

    def evaluate(pose, z):
        K = spring_state(ss, pose, z, energy=False, derivatives=False).K
        return K, quantity_values(K, quantity, None if dsub is None else dsub[pose])

    return _assemble(config, quantity, ang, ss, parts, evaluate, tol)


#: Poses per chunk of a platform's search by control dimension (memory only: every pose's search is its own, and
#: a 2-D or 3-D pose may hold up to 16,384 or 32,768 live boxes of some kB each).
_PLATFORM_CHUNK = {0: 1024, 1: 256}
_PLATFORM_CHUNK_ABOVE = 8


def _platform_range(config: Configuration, quantity, ang, *, load, space, geometric, tol, levels,
                    progress) -> DirectionalRange:
    """:func:`directional_range` of a platform: the quantities of ``K' = D K_X D``, ``D = diag(1, 1, 1 / L)`` with
    the characteristic length ``L``, and ``k_d`` along ``(cos a, sin a, 0)`` (SPEC section 12), by the branch and
    bound of :mod:`._platform_control`; the reported ``K`` is ``K_X`` itself."""
    from ._platform_control import platform_extremes, platform_values, scaled_space

    valid = config.valid
    raw = spring_space(config.subset(valid), space=space, load=load, geometric=geometric)
    ss = scaled_space(raw, config.mechanism.characteristic_length)
    n, m = ss.n_poses, ss.m
    levels = DEFAULT_LEVELS * max(m, 1) if levels is None else int(levels)
    d3 = None
    if ang is not None:
        a = np.deg2rad(ang[valid])
        d3 = np.stack([np.cos(a), np.sin(a), np.zeros_like(a)], axis=-1)
    searched = {"min": [], "max": []}
    if m > 0:
        chunk = _PLATFORM_CHUNK.get(m, _PLATFORM_CHUNK_ABOVE)
        for i in range(0, n, chunk):
            sub = ss.subset(slice(i, i + chunk))
            dchunk = None if d3 is None else d3[i:i + chunk]
            for sense in ("min", "max"):
                searched[sense].append(platform_extremes(sub, quantity, sense, dchunk, tol, levels))
            report_progress(progress, min(i + chunk, n), n, "directional poses")
    parts = _search_parts(ss, searched)

    def evaluate(pose, z):
        # the value from the scaled space, as the search evaluated it (bit for bit); the reported K_X from the
        # raw one, not D^-1 K' D^-1, which would differ from K_X in its last bits
        Ks = spring_state(ss, pose, z, energy=False, derivatives=False).K
        K = spring_state(raw, pose, z, energy=False, derivatives=False).K
        return K, platform_values(Ks, quantity, None if d3 is None else d3[pose])

    return _assemble(config, quantity, ang, ss, parts, evaluate, tol)


def _search_parts(ss: SpringSpace, searched: dict) -> dict:
    """Per sense ``(z, bound, feasible, certified)`` of every pose of ``ss`` from its chunks' searches
    (``bound`` None for ``m = 0``: the value is the bound)."""
    n, m = ss.n_poses, ss.m
    parts = {}
    for sense in ("min", "max"):
        if m == 0:
            z = np.zeros((n, 0))
            feas = ss.feasible(np.arange(n), z, 1e-9)
            parts[sense] = (z, None, feas, np.ones(n, dtype=bool))
        else:
            done = searched[sense]
            parts[sense] = tuple(np.concatenate([p[k] for p in done]) if done else
                                 np.zeros((0, m) if k == 0 else (0,), dtype=bool if k >= 2 else float)
                                 for k in range(4))
    return parts


def _assemble(config: Configuration, quantity, ang, ss: SpringSpace, parts: dict, evaluate, tol) -> DirectionalRange:
    """The :class:`DirectionalRange` of the valid poses' searches ``parts`` (:func:`_search_parts`):
    ``evaluate(pose, z) -> (K, value)`` gives the reported ``K_x`` and the quantity's exact value at rows ``z``."""
    N = config.n_poses
    valid = config.valid
    n = ss.n_poses
    dofs = ss.A.shape[-1]
    feasible = np.ones(n, dtype=bool)
    certified = np.ones(n, dtype=bool)
    out = {}
    # the extremes' exact values, both senses in one evaluation (row by row: the same as one by one)
    zz = np.concatenate([np.where(np.isfinite(parts[s][0]), parts[s][0], 0.0) for s in ("min", "max")])
    K2, v2 = evaluate(np.tile(np.arange(n), 2), zz) if n else (np.zeros((0, dofs, dofs)), np.zeros(0))
    for j, sense in enumerate(("min", "max")):
        z, bound, feas, cert = parts[sense]
        K, value = K2[j * n:(j + 1) * n], v2[j * n:(j + 1) * n]
        if bound is None:
            bound = value
        value = np.where(feas, value, np.nan)
        with np.errstate(invalid="ignore"):
            gap = np.where(np.isinf(value) & (bound == value), 0.0, np.abs(bound - value))
        if sense == "min":
            bound = np.minimum(bound, value)
        else:
            bound = np.maximum(bound, value)
        cert &= ~feas | (gap <= tol * np.abs(value) * (1 + 1e-6)) | (np.isinf(value) & (gap == 0))
        out[sense] = (value, bound, np.where(feas, gap, np.nan), z, K)
        feasible &= feas
        certified &= cert
    extremes = {}
    for sense, (value, bound, gap, z, K) in out.items():
        fields = []
        for a in (value, bound, gap, z, K):
            full = np.full((N,) + a.shape[1:], np.nan)
            full[valid] = a
            full[valid & ~_expand(valid, feasible)] = np.nan
            fields.append(full)
        extremes[sense] = DirectionalExtreme(*fields)
    cert_all = np.ones(N, dtype=bool)
    cert_all[valid] = certified
    return DirectionalRange(quantity, config.x, ang, _expand(valid, feasible), extremes["min"], extremes["max"],
                            cert_all)


def _in_processes(config: Configuration, workers: int, progress, ang, **kwargs):
    """:func:`directional_range` with its poses shared among ``workers`` forked processes
    (:func:`vsmlab.analysis._pool.share_poses`: blocks of poses dealt in turn, each a ``directional_range`` of
    its own), or None where that does not apply (too few poses, no fork, or an estimate on one core under
    ``share_poses``' threshold).  ``ang`` (N,): every pose's direction (``kdir``), else None.

    Every pose's search depends on that pose alone (its budget too: ``_MAX_LIVE_PER_POSE``, the levels), so
    the blocks' results put back in place are those of one batch, bit for bit.  The compiled kernels and the
    spring tables are loaded before the fork, so that the workers inherit them.
    """
    from .._pool import share_poses
    from ._cost import estimate_seconds

    valid = config.valid
    cost = estimate_seconds([(config.mechanism, 1)], 0, kwargs["load"], kwargs["geometric"],
                            quantity=kwargs["quantity"], poses=int(np.count_nonzero(valid)), cores=1)

    def block(rows):
        return _range_arrays(directional_range(config.subset(rows), direction=None if ang is None else ang[rows],
                                               **kwargs))

    def before_fork():
        # what every worker would otherwise load on its own: the compiled kernels (some 0.7 s from Numba's
        # cache) and the spring tables (built once per law and process)
        from ._kernels import load_kernels
        spring_space(config.subset(np.flatnonzero(valid)[:1]), space=kwargs["space"], load=kwargs["load"],
                     geometric=kwargs["geometric"]).tables
        load_kernels()

    columns = share_poses(block, valid, workers, estimate=cost.seconds, before_fork=before_fork,
                          progress=progress, what="directional poses")
    if columns is None:
        return None
    feasible, certified, *fields = columns
    n = len(DirectionalExtreme.__dataclass_fields__)
    return DirectionalRange(kwargs["quantity"], config.x, ang, feasible, DirectionalExtreme(*fields[:n]),
                            DirectionalExtreme(*fields[n:]), certified)


def _range_arrays(rng: DirectionalRange) -> tuple:
    """A :class:`DirectionalRange`'s per-pose arrays as plain values (what a forked worker sends back):
    ``(feasible, certified, *minimum's fields, *maximum's fields)``."""
    ext = [getattr(e, f) for e in (rng.minimum, rng.maximum) for f in DirectionalExtreme.__dataclass_fields__]
    return (rng.feasible, rng.certified, *ext)


def _expand(valid, sub):
    out = np.zeros(valid.shape, dtype=bool)
    out[valid] = sub
    return out


# --------------------------------------------------------------------------------------------------
# the reachable set at a pose
# --------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class StiffnessEnvelope:
    """For every direction the certified min and max of ``k_d`` over the preload, and sample ellipses.

    ``k_d = d^T K d`` is the square of the support function of the stiffness ellipse of ``K`` (semi-axes
    ``sqrt(lambda)`` along the eigenvectors), so ``sqrt(max k_d)`` is the support function of the convex hull
    of every reachable ellipse, and every reachable ellipse contains the convex set
    ``{y : y . d <= sqrt(min k_d) for all d}`` (:func:`support_curve` draws both).

    Attributes
    ----------
    x : ndarray, shape (N, 2)
    direction_deg : ndarray, shape (D,)
        Directions in ``[0, 180)`` (``k_d`` has period 180 degrees).
    kdir_min, kdir_max : ndarray, shape (N, D)
    bound_min, bound_max : ndarray, shape (N, D)
        Their certificates.
    certified : ndarray of bool, shape (N, D)
    samples : ndarray, shape (N, S, 2, 2)
        Reachable ``K_x`` at feasible points of a grid over the preload (NaN where a pose has fewer).
    """

    x: np.ndarray
    direction_deg: np.ndarray
    kdir_min: np.ndarray
    kdir_max: np.ndarray
    bound_min: np.ndarray
    bound_max: np.ndarray
    certified: np.ndarray
    samples: np.ndarray


def stiffness_envelope(config: Configuration, *, directions: int = 180, samples: int = 5, load=None,
                       space: str = "consistent", geometric: bool = False, tol: float = DEFAULT_RTOL,
                       progress=None):
    """The envelope of the reachable stiffness ellipses at every pose of a configuration.

    Parameters
    ----------
    config : Configuration
    directions : int, optional
        Directions in ``[0, 180)`` (default 180, one per degree).
    samples : int, optional
        Grid points per control coordinate of the sample ellipses (default 5).
    load, space, geometric, tol
        As :func:`directional_range`.
    progress : callable, optional
        ``progress(done, total, "directional poses")``, passed on to :func:`directional_range` (every pose
        times every direction).

    Returns
    -------
    StiffnessEnvelope
        For a platform: ``k_d`` along translations at the pose's orientation, and the sample ellipses of
        ``K_X``'s translational block (``x, y``), whose support function that ``k_d`` is.

    Raises
    ------
    OptionError
        For ``directions`` or ``samples`` below 2.
    """
    for name, v in (("directions", directions), ("samples", samples)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 2:
            raise OptionError(f"{name}={v!r} must be an integer >= 2")
    N = config.n_poses
    ang = np.arange(directions) * (180.0 / directions)
    rows = np.repeat(np.arange(N), directions)
    rng = directional_range(config.subset(rows), "kdir", direction=np.tile(ang, N), load=load, space=space,
                            geometric=geometric, tol=tol, progress=progress)
    shape = (N, directions)
    ss = spring_space(config.subset(config.valid), space=space, load=load, geometric=geometric)
    gp, gz = grid_points(ss, samples)
    Ks = spring_state(ss, gp, gz, energy=False, derivatives=False).K if gp.size else np.zeros((0, 2, 2))
    # a platform's ellipses are of its translational block: d^T K_X d for d = (cos a, sin a, 0) is k_d there
    Ks = Ks[:, :2, :2]
    count = np.bincount(gp, minlength=ss.n_poses)
    S = int(count.max(initial=0))
    out = np.full((N, max(S, 1), 2, 2), np.nan)
    where = np.flatnonzero(config.valid)
    slot = np.arange(gp.size) - np.searchsorted(gp, gp)
    out[where[gp], slot] = Ks
    return StiffnessEnvelope(config.x, ang, rng.minimum.value.reshape(shape), rng.maximum.value.reshape(shape),
                             rng.minimum.bound.reshape(shape), rng.maximum.bound.reshape(shape),
                             rng.certified.reshape(shape), out)


def support_curve(direction_deg, kdir, points: int = 720):
    """The boundary of ``{y : y . d(a) <= sqrt(k_d(a)) for every sampled a}``, a closed convex curve.

    Parameters
    ----------
    direction_deg : array-like, shape (D,)
        Directions in ``[0, 180)``; ``k_d`` is extended by its period of 180 degrees.
    kdir : array-like, shape (D,)
        ``k_d >= 0`` along them.
    points : int, optional
        Points of the curve (polar angles), default 720.

    Returns
    -------
    ndarray, shape (points + 1, 2)
        Closed (the last point is the first).
    """
    a = np.radians(np.concatenate([np.asarray(direction_deg, float), np.asarray(direction_deg, float) + 180.0]))
    h = np.sqrt(np.maximum(np.concatenate([kdir, kdir]), 0.0))
    phi = np.linspace(0.0, 2.0 * np.pi, points + 1)
    c = np.cos(phi[:, None] - a[None, :])
    with np.errstate(divide="ignore"):
        rho = np.min(np.where(c > 1e-9, h[None, :] / np.where(c > 1e-9, c, 1.0), np.inf), axis=1)
    return np.stack([rho * np.cos(phi), rho * np.sin(phi)], axis=-1)
