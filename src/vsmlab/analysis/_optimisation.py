"""The stiffness range that redundant actuation can reach: max and min of ``ln det K_x`` (SPEC section 6).

At each pose the joint torques are ``tau = tau_0 + N u`` (:func:`~vsmlab.analysis.preload_space`); an SEA then has
deflection ``gamma = s^-1(tau)`` and a VIA holds its torque with a free co-contraction.  Every spring stays
inside ``|gamma| <= gamma_max``.  Two paths compute the extremes:

``exact`` (vectorised over all poses at once)
    For zero load, no geometric term, stiffening springs (``s'`` non-decreasing in ``|gamma|``), a preload
    space of dimension 0, 1 or 2, and VIAs only where there is no preload space.  ``det K_x`` is then
    non-decreasing in every joint stiffness (Cauchy-Binet: ``det = sum_{i<j} k_i k_j m_ij^2``) and every
    ``k_j`` is non-decreasing in ``|tau_j|``, so along every ray from ``u = 0`` the determinant grows: the
    minimum is at ``u = 0`` with zero co-contraction and the maximum is on the boundary of the feasible set.
    In 1-D that is an end of the feasible interval; in 2-D the maximum is searched on every edge of the
    feasible polygon (vertices included), by a dense sample of each edge followed by golden-section
    refinement around the best sample.
``general`` (one SciPy SLSQP problem per pose, several starts)
    For loads, the geometric term, any spring law, VIAs inside a preload space and preload spaces of any
    dimension.  Starts are the best, mutually distant points of a random sample of the feasible set and of
    its boundary.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._shared import check_progress, report_progress
from ..errors import OptionError
from ..model import VIA
from ._kinematics import Configuration, actuated_hessians
from ._preload import PreloadSpace, as_load, net_force, preload_space
from ._stiffness import det_congruence, lndet_2x2, pair_minors

__all__ = ["StiffnessExtreme", "StiffnessRange", "stiffness_range", "exact_path_applies", "METHODS"]

#: The optimisation paths by name (see the module docstring); ``auto`` takes ``exact`` whenever it applies.
METHODS = ("auto", "exact", "general")
#: Samples per polygon edge in the exact 2-D search, endpoints (the polygon's vertices) included.  On all
#: 75,848 grid poses (N = 201) of 2R^R^R and 4R^RR, both geometries, 5 already match a 360-ray boundary scan
#: refined locally (3 do not: 5e-4 below it); 7 keeps a margin.
EDGE_SAMPLES = 7
#: Illinois (regula falsi) iterations on the slope of ``det K`` in an interval that holds a local maximum.
#: Over the 2-D cells of Table 1, 4 iterations come within 1e-11 and 5 within 1e-14 of 40; 8 keeps a margin.
REFINE_ITERATIONS = 8
#: Relative slack on the torque bounds when checking feasibility of a candidate: SLSQP satisfies its
#: inequality constraints only to about its tolerance times the torque scale, and torques at ``s(gamma_max)``
#: are recomputed through ``s^-1``; 1e-9 absorbs both and is far below any meaningful violation.
BOUND_RTOL = 1e-9


@dataclass(frozen=True)
class StiffnessExtreme:
    """One extreme (the minimum or the maximum) of the Cartesian stiffness at every pose.

    Attributes
    ----------
    lndet : ndarray, shape (N,)
        ``ln det K_x``; NaN where infeasible, ``-inf`` where ``K_x`` is not positive definite.
    K : ndarray, shape (N, 2, 2)
        Cartesian stiffness.
    torque : ndarray, shape (N, p)
        Net joint torques of the actuated coordinates.
    deflection : ndarray, shape (N, n_springs)
        Spring deflections in the order of ``Mechanism.spring_labels``.
    preload : ndarray, shape (N, d)
        Preload coordinates ``u``.
    residual_force : ndarray, shape (N, 2)
        ``A^T tau - f``: the net end-effector force the torques leave unbalanced (zero for the
        consistent preload space; the ``paper`` space generally leaves one).
    """

    lndet: np.ndarray
    K: np.ndarray
    torque: np.ndarray
    deflection: np.ndarray
    preload: np.ndarray
    residual_force: np.ndarray


@dataclass(frozen=True)
class StiffnessRange:
    """Minimum and maximum Cartesian stiffness at a batch of poses.

    Attributes
    ----------
    x : ndarray, shape (N, 2)
    solution : tuple of int
    preload_space : str
    load : ndarray, shape (2,)
    geometric : bool
        Whether the geometric term ``sum_j tau_j H_j`` is included.
    method : str
        ``"exact"`` or ``"general"``.
    feasible : ndarray of bool, shape (N,)
        Whether the springs can balance the load at the pose.
    minimum, maximum : StiffnessExtreme
        The preload (and co-contraction) that minimises / maximises ``ln det K_x`` at each pose.

    See Also
    --------
    stiffness_range : Builds it.
    """

    x: np.ndarray
    solution: tuple
    preload_space: str
    load: np.ndarray
    geometric: bool
    method: str
    feasible: np.ndarray
    minimum: StiffnessExtreme
    maximum: StiffnessExtreme

    @property
    def sv(self) -> np.ndarray:
        r"""Stiffness variation ``sv = ln det K_max - ln det K_min`` at each pose (SPEC section 7).

        .. math:: sv(x) = \ln\det K_{x,\max} - \ln\det K_{x,\min}
        """
        return self.maximum.lndet - self.minimum.lndet


# --------------------------------------------------------------------------------------------------
# joint stiffness as a function of joint torque
# --------------------------------------------------------------------------------------------------
def _spring_groups(mech):
    """Group actuated coordinates by spring law, so each law is evaluated once on all its columns.

    Parameters
    ----------
    mech : Mechanism
        The mechanism.

    Returns
    -------
    list of (SpringLaw, ndarray of int)
        Each distinct law (compared by value) with the indices of its actuated coordinates.
    """
    groups = {}
    for k, c in enumerate(mech.actuated):
        groups.setdefault(c.joint.spring, []).append(k)
    return [(s, np.array(cols)) for s, cols in groups.items()]


def _caps(mech):
    """Torque capacity of every actuated joint, shape (p,): ``s(gamma_max)``, twice that for a VIA."""
    return np.array([c.joint.torque_capacity() for c in mech.actuated])


def exact_path_applies(mech, space_dim: int, load, geometric: bool) -> tuple:
    """Whether the exact vectorised path is valid, and why not.

    The exact path needs zero load, no geometric term, stiffening springs (``SpringLaw.is_stiffening``), a
    preload space of dimension at most 2, and no VIA when the preload space is not trivial.

    Parameters
    ----------
    mech : Mechanism
        The mechanism.
    space_dim : int
        Dimension of the preload space (``PreloadSpace.dim``, ``p - 2``).
    load : array-like, shape (2,), or None
        End-effector load.
    geometric : bool
        Whether the geometric stiffness term is included.

    Returns
    -------
    ok : bool
        Whether :func:`stiffness_range` can take the exact path.
    reason : str
        The first condition that fails, e.g. ``"a load is applied"``; empty when ``ok``.

    Raises
    ------
    InputError
        If ``load`` is not None or two finite numbers.

    Examples
    --------
    >>> import vsmlab
    >>> from vsmlab.analysis import exact_path_applies
    >>> mech = vsmlab.design("3R^RR")
    >>> exact_path_applies(mech, 1, None, False)
    (True, '')
    >>> exact_path_applies(mech, 1, [1.0, 0.0], False)
    (False, 'a load is applied')
    """
    if np.any(as_load(load) != 0):
        return False, "a load is applied"
    if geometric:
        return False, "the geometric stiffness term is included"
    if not all(c.joint.spring.is_stiffening for c in mech.actuated):
        return False, "a spring's stiffness is not non-decreasing in |gamma|"
    if space_dim > 2:
        return False, f"the preload space has dimension {space_dim} > 2"
    if mech.has_via and space_dim > 0:
        return False, "a VIA joint lies in a preload space"
    return True, ""


# --------------------------------------------------------------------------------------------------
# exact path
# --------------------------------------------------------------------------------------------------
def _exact(config: Configuration, space: PreloadSpace):
    """Preload coordinates of the minimum (``u = 0``) and of the global maximum.

    Parameters
    ----------
    config : Configuration
        Valid poses only.
    space : PreloadSpace
        At the same poses, of dimension 0, 1 or 2.

    Returns
    -------
    u_min, u_max : ndarray, shape (N, d)
    """
    mech = config.mechanism
    A = config.A
    N = A.shape[0]
    d = space.dim
    u_min = np.zeros((N, d))
    if d == 0 or N == 0:
        return u_min, np.zeros((N, d))
    pairs, m2 = pair_minors(A)
    groups = [(spring.torque_stiffness_table(), cols) for spring, cols in _spring_groups(mech)]
    if d == 1:
        # the maximum is at an end of the feasible interval; both ends are evaluated
        a = space.basis[..., 0] / _caps(mech)
        t = 1.0 / np.max(np.abs(a), axis=1)
        cand = np.stack([t, -t], axis=1)  # (N, 2)
        k, _ = _table_state(groups, space.basis[:, None, :, 0] * cand[..., None])
        f = det_congruence(m2, k, pairs)
        return u_min, cand[np.arange(N), np.argmax(f, axis=1)][:, None]
    if d == 2:
        return u_min, _exact_polygon_max(space, mech, groups, pairs, m2)
    raise OptionError("the exact path handles preload spaces of dimension <= 2")  # pragma: no cover


def _table_state(groups, tau):
    """Joint stiffness and its torque derivative from the Hermite tables.

    Parameters
    ----------
    groups : list of (TorqueStiffnessTable, ndarray of int)
        One table per distinct law with its columns.
    tau : ndarray, shape (..., p)
        Joint torques.

    Returns
    -------
    k, dk : ndarray, shape (..., p)
        ``kappa(tau)`` and ``d kappa / d tau``.
    """
    k = np.empty_like(tau)
    dk = np.empty_like(tau)
    for table, cols in groups:
        k[..., cols], dk[..., cols] = table(tau[..., cols])
    return k, dk


def _exact_polygon_max(space, mech, groups, pairs, m2):
    """Global maximiser of ``det K`` on the boundary of ``{u : |a_j . u| <= 1}``, ``a_j = N_j / cap_j``.

    Returns shape (N, 2).  By the central symmetry of the objective (odd laws: ``k(-tau) = k(tau)``) only the
    edges on the lines ``a_j . u = +1`` are searched; their mirror images give the same values.

    Each edge is sampled at :data:`EDGE_SAMPLES` points (its two vertices included).  Between two samples
    the derivative of ``det K`` along the edge tells where a local maximum lies (slope from + to -); such an
    interval is refined only if its upper bound (every joint stiffness at the larger of its two end values:
    ``det`` is monotone in each ``k`` and ``k`` is monotone in ``|tau|``) beats the best sample, by the
    Illinois variant of regula falsi on the slope.  All of it is batched over poses.

    Parameters
    ----------
    space : PreloadSpace
        Of dimension 2, at N poses.
    mech : Mechanism
        The mechanism.
    groups : list of (TorqueStiffnessTable, ndarray of int)
        From :func:`_spring_groups`, with each law's table.
    pairs, m2 : list of (int, int), ndarray, shape (N, P)
        From :func:`~vsmlab.analysis.pair_minors`.

    Returns
    -------
    ndarray, shape (N, 2)
        The maximising preload coordinates ``u``.
    """
    basis = space.basis
    a = basis / _caps(mech)[None, :, None]  # (N, p, 2)
    N, p, _ = a.shape
    norm = np.linalg.norm(a, axis=-1)  # (N, p)
    with np.errstate(divide="ignore", invalid="ignore"):
        u0 = a / (norm * norm)[..., None]  # foot of the line a_j . u = 1
        direction = np.stack([-a[..., 1], a[..., 0]], axis=-1) / norm[..., None]
    alpha = np.einsum("nid,njd->nji", a, u0)  # constraint i along edge j at t = 0
    beta = np.einsum("nid,njd->nji", a, direction)  # its rate of change along edge j
    # a constraint whose rate along the edge is below 1e-14 (|a| and |direction| are O(1)) is parallel to it:
    # it then holds along the whole edge or nowhere, decided by its value at t = 0 with a 1e-12 slack
    flat = np.abs(beta) <= 1e-14
    with np.errstate(divide="ignore", invalid="ignore"):
        lo = np.where(beta > 0, (-1.0 - alpha) / beta, (1.0 - alpha) / beta)
        hi = np.where(beta > 0, (1.0 - alpha) / beta, (-1.0 - alpha) / beta)
    inside = np.abs(alpha) <= 1.0 + 1e-12
    lo = np.where(flat, np.where(inside, -np.inf, np.inf), lo)
    hi = np.where(flat, np.where(inside, np.inf, -np.inf), hi)
    tlo = np.max(lo, axis=-1)  # (N, p)
    thi = np.min(hi, axis=-1)
    edge = (norm > 0) & np.isfinite(tlo) & np.isfinite(thi) & (tlo <= thi)
    # from here on a flat list of the E edges that exist, grouped by pose (C order of the (N, p) mask)
    pose, j = np.nonzero(edge)
    tlo, thi = tlo[pose, j], thi[pose, j]
    u0, direction = u0[pose, j], direction[pose, j]  # (E, 2)
    tau0 = np.einsum("epd,ed->ep", basis[pose], u0)  # torques along an edge: tau0 + t * dtau, (E, p)
    dtau = np.einsum("epd,ed->ep", basis[pose], direction)
    # On edge j joint j holds its full torque: its stiffness is the constant kappa(cap_j) and it drops out of
    # the search.  Only the other p - 1 joints are evaluated; the minors are split into the pairs among
    # them and the pairs with joint j:  det = sum_{a<b} k_a k_b m_ab^2 + k_j sum_a k_a m_aj^2.
    others = np.array([[i for i in range(p) if i != jj] for jj in range(p)], dtype=np.intp)  # (p, p - 1)
    q_of = {pair: q for q, pair in enumerate(pairs)}
    sub_pairs = [(a, b) for a in range(p - 1) for b in range(a + 1, p - 1)]
    sub_q = np.array([[q_of[tuple(sorted((o[a], o[b])))] for a, b in sub_pairs] for o in others], dtype=np.intp)
    cross_q = np.array([[q_of[tuple(sorted((o[a], jj)))] for a in range(p - 1)] for jj, o in enumerate(others)],
                       dtype=np.intp)
    cols = others[j]  # (E, p - 1)
    tau0 = np.take_along_axis(tau0, cols, axis=1)
    dtau = np.take_along_axis(dtau, cols, axis=1)
    m2e = m2[pose]
    m2_sub = np.take_along_axis(m2e, sub_q[j], axis=1)  # (E, P')
    m2_cross = np.take_along_axis(m2e, cross_q[j], axis=1)  # (E, p - 1)
    k_cap = np.array([float(c.joint.spring.stiffness(c.joint.spring.gamma_max)) for c in mech.actuated])[j]
    spring_of = np.empty(p, dtype=np.intp)
    for g, (_, gcols) in enumerate(groups):
        spring_of[gcols] = g
    col_group = spring_of[cols]  # (E, p - 1)

    def stiffness(e, tau):
        """Joint stiffness kappa and d kappa / d tau of the p - 1 free joints of edges e, tau (C, [S,] p - 1)."""
        if len(groups) == 1:
            return groups[0][0](tau)
        k = np.empty_like(tau)
        dk = np.empty_like(tau)
        g_of = col_group[e] if tau.ndim == 2 else col_group[e][:, None, :]
        for g, (table, _) in enumerate(groups):
            m = np.broadcast_to(g_of == g, tau.shape)
            k[m], dk[m] = table(tau[m])
        return k, dk

    def det_and_slope(e, k, dk):
        """The determinant and its rate along the edge from the free joints' k and rates dk, (C, [S,] p - 1)."""
        ms, mc, kc = m2_sub[e], m2_cross[e], k_cap[e]
        if k.ndim == 3:
            ms, mc, kc = ms[:, None, :], mc[:, None, :], kc[:, None]
        D = kc * np.sum(k * mc, axis=-1)
        dD = kc * np.sum(dk * mc, axis=-1) if dk is not None else None
        for q, (a, b) in enumerate(sub_pairs):
            D = D + k[..., a] * k[..., b] * ms[..., q]
            if dk is not None:
                dD = dD + (dk[..., a] * k[..., b] + k[..., a] * dk[..., b]) * ms[..., q]
        return D, dD

    def slope_and_det(e, t):
        """The determinant and its derivative along the edge at parameter t, for edges e; shapes (C,)."""
        k, dk = stiffness(e, tau0[e] + t[:, None] * dtau[e])
        return det_and_slope(e, k, dk * dtau[e])

    S = EDGE_SAMPLES
    every = np.arange(pose.size)
    t = tlo[:, None] + (thi - tlo)[:, None] * np.linspace(0.0, 1.0, S)  # (E, S)
    k, dk = stiffness(every, tau0[:, None, :] + t[..., None] * dtau[:, None, :])  # (E, S, p - 1)
    D, dD = det_and_slope(every, k, dk * dtau[:, None, :])  # (E, S)

    # best sample of every pose: the sample's det, edge and parameter
    s_best = np.argmax(D, axis=1)
    cand_D = D[np.arange(pose.size), s_best]
    cand_t = t[np.arange(pose.size), s_best]
    cand_e = np.arange(pose.size)
    best_D = np.full(N, -np.inf)
    np.maximum.at(best_D, pose, cand_D)

    # intervals that hold a local maximum and whose upper bound beats the best sample of their pose
    rise = (dD[:, :-1] > 0) & (dD[:, 1:] <= 0)
    ub = det_and_slope(every, np.maximum(k[:, :-1, :], k[:, 1:, :]), None)[0]  # (E, S - 1)
    # an interval is refined only if its bound beats the best sample by more than round-off (1e-14 relative)
    e_idx, s_idx = np.nonzero(rise & (ub > best_D[pose][:, None] * (1.0 + 1e-14)))
    if e_idx.size:
        left, right = t[e_idx, s_idx], t[e_idx, s_idx + 1]
        g_left, g_right = dD[e_idx, s_idx], dD[e_idx, s_idx + 1]
        side = np.zeros(left.shape)
        root = left
        for _ in range(REFINE_ITERATIONS):
            with np.errstate(divide="ignore", invalid="ignore"):
                root = (left * g_right - right * g_left) / (g_right - g_left)
            root = np.where(np.isfinite(root), np.clip(root, left, right), 0.5 * (left + right))
            g_root = slope_and_det(e_idx, root)[1]
            go_right = g_root > 0  # the maximum lies to the right of root
            left = np.where(go_right, root, left)
            g_left = np.where(go_right, g_root, np.where(side < 0, 0.5 * g_left, g_left))
            right = np.where(go_right, right, root)
            g_right = np.where(go_right, np.where(side > 0, 0.5 * g_right, g_right), g_root)
            side = np.where(go_right, 1.0, -1.0)
        cand_D = np.concatenate([cand_D, slope_and_det(e_idx, root)[0]])
        cand_t = np.concatenate([cand_t, root])
        cand_e = np.concatenate([cand_e, e_idx])
    # the best candidate of every pose: sort by pose, then by decreasing det, and take the first
    cand_pose = pose[cand_e]
    order = np.lexsort((-cand_D, cand_pose))
    first = order[np.r_[True, cand_pose[order][1:] != cand_pose[order][:-1]]]
    u_max = np.zeros((N, 2))
    e_best = cand_e[first]
    u_max[cand_pose[first]] = u0[e_best] + cand_t[first][:, None] * direction[e_best]
    return u_max


# --------------------------------------------------------------------------------------------------
# evaluation of a preload choice (shared by both paths)
# --------------------------------------------------------------------------------------------------
def _evaluate(mech, A, space_basis, t0, u, lam, hessians=None):
    """Torques, deflections and stiffness of preload choices ``u`` with VIA co-contractions ``lam``.

    Parameters
    ----------
    mech : Mechanism
        The mechanism.
    A : ndarray, shape (N, p, 2)
        ``d q_a / d x``.
    space_basis : ndarray, shape (N, p, d)
        Preload basis ``N``.
    t0 : ndarray, shape (N, p)
        Particular torques ``tau_0``.
    u : ndarray, shape (N, S, d)
        ``S`` preload choices per pose.
    lam : ndarray, shape (N, S, v)
        Co-contraction of each of the ``v`` VIAs in ``[0, 1]``: 0 is the least ``gamma_1`` of
        :meth:`~vsmlab.model.VIA.cocontraction_interval`, 1 the largest.
    hessians : ndarray, shape (N, p, 2, 2), optional
        Adds the geometric term when given.

    Returns
    -------
    tau : ndarray, shape (N, S, p)
    gamma : ndarray, shape (N, S, n_springs)
    K : ndarray, shape (N, S, 2, 2)
    lndet : ndarray, shape (N, S)
    """
    tau = t0[:, None, :] + np.einsum("npd,nsd->nsp", space_basis, u)
    coords = mech.actuated
    gam_cols, k_cols = [], []
    v = 0
    for j, c in enumerate(coords):
        spring = c.joint.spring
        tj = tau[..., j]
        if isinstance(c.joint, VIA):
            lo, hi = c.joint.cocontraction_interval(np.clip(tj, -c.joint.torque_capacity(), c.joint.torque_capacity()))
            g1 = lo + lam[..., v] * (hi - lo)
            g2 = c.joint.antagonist(tj, g1)
            v += 1
            gam_cols += [g1, g2]
            k_cols.append(spring.stiffness(g1) + spring.stiffness(g2))
        else:
            g = spring.inverse(tj, clip=True)
            gam_cols.append(g)
            k_cols.append(spring.stiffness(g))
    k = np.stack(k_cols, axis=-1)
    gamma = np.stack(gam_cols, axis=-1)
    K = _congruence(A, k)
    if hessians is not None:
        K = K + np.einsum("nsp,npij->nsij", tau, hessians)
        K = 0.5 * (K + np.swapaxes(K, -1, -2))
    return tau, gamma, K, lndet_2x2(K)


def _congruence(A, k):
    """``A^T diag(k) A`` for every pose and candidate, without a 3-operand einsum.

    Parameters
    ----------
    A : ndarray, shape (N, p, 2)
    k : ndarray, shape (N, S, p)

    Returns
    -------
    ndarray, shape (N, S, 2, 2)
    """
    a0, a1 = A[:, None, :, 0], A[:, None, :, 1]
    K = np.empty(k.shape[:2] + (2, 2))
    K[..., 0, 0] = np.sum(k * a0 * a0, axis=-1)
    K[..., 0, 1] = K[..., 1, 0] = np.sum(k * a0 * a1, axis=-1)
    K[..., 1, 1] = np.sum(k * a1 * a1, axis=-1)
    return K


def _unloaded_minimum(mech, config, d):
    """The minimum of the exact path: no preload, no co-contraction, every spring at zero deflection.

    Parameters
    ----------
    mech : Mechanism
    config : Configuration
        Valid poses.
    d : int
        Preload space dimension.

    Returns
    -------
    StiffnessExtreme
    """
    N = config.n_poses
    k0 = np.array([c.joint.n_springs * float(c.joint.spring.stiffness(0.0)) for c in mech.actuated])
    K = _congruence(config.A, np.broadcast_to(k0, (N, 1, k0.size)))[:, 0]
    return StiffnessExtreme(lndet_2x2(K), K, np.zeros((N, mech.p)), np.zeros((N, len(mech.spring_labels))),
                            np.zeros((N, d)), np.zeros((N, 2)))


def _extreme(mech, config, space, u, lam, hessians):
    """The :class:`StiffnessExtreme` of one preload choice ``u`` (N, d) and co-contraction ``lam`` (N, v)."""
    tau, gamma, K, ld = _evaluate(mech, config.A, space.basis, space.particular, u[:, None], lam[:, None], hessians)
    tau, gamma, K, ld = tau[:, 0], gamma[:, 0], K[:, 0], ld[:, 0]
    resid = net_force(config.A, tau) - space.load
    return StiffnessExtreme(ld, K, tau, gamma, u, resid)


# --------------------------------------------------------------------------------------------------
# general path
# --------------------------------------------------------------------------------------------------
def _general(config, space, hessians, starts, rng, progress):
    """Per-pose SLSQP from several starts for the minimum and maximum.

    Returns
    -------
    feasible : ndarray of bool, shape (N,)
    out : dict
        ``out["min"]`` and ``out["max"]``: preload coordinates (N, d) and co-contractions (N, v), NaN where
        infeasible.
    """
    from scipy.optimize import minimize  # imported here: SciPy's optimiser costs 0.7 s at start-up
    mech = config.mechanism
    N, p = config.A.shape[:2]
    d = space.dim
    nv = sum(isinstance(c.joint, VIA) for c in mech.actuated)
    caps = _caps(mech)
    feasible = np.zeros(N, dtype=bool)
    out = {s: (np.full((N, d), np.nan), np.full((N, nv), np.nan)) for s in ("min", "max")}
    # random samples per pose from which the starts are picked: enough to cover the boundary of a 2-D
    # feasible polygon at a few degrees, and a one-off cost next to the SLSQP runs
    n_samples = 192 if d + nv > 0 else 1
    scale = 0.0

    report_progress(progress, 0, N, "optimising poses")
    for n in range(N):
        if n:
            report_progress(progress, n, N, "optimising poses")
        A_n = config.A[n:n + 1]
        B_n = space.basis[n:n + 1]
        t0_n = space.particular[n:n + 1]
        H_n = None if hessians is None else hessians[n:n + 1]
        Bm = space.basis[n]
        t0 = space.particular[n]

        def evaluate(Z):
            Z = np.atleast_2d(Z)
            ld = _evaluate(mech, A_n, B_n, t0_n, Z[None, :, :d], Z[None, :, d:], H_n)[3][0]
            # ln det of a non-positive-definite K is -inf; -1e3 (det ~ 1e-434) keeps SLSQP's arithmetic finite
            return np.where(np.isfinite(ld), ld, -1e3)

        def torque_slack(Z):
            tau = t0 + Bm @ Z[:d]
            return np.concatenate([caps - tau, caps + tau])

        slack_jac = np.zeros((2 * p, d + nv))
        slack_jac[:p, :d] = -Bm
        slack_jac[p:, :d] = Bm

        # starts: a feasible centre, random points on the boundary of the feasible set (seen from the
        # centre, where maxima lie for stiffening laws) and inside it
        z_mid = np.full(nv, 0.5)
        if d == 0:
            if np.any(np.abs(t0) > caps * (1 + BOUND_RTOL)):
                continue
            centre = np.zeros(0)
            Z = np.concatenate([np.zeros((n_samples, 0)), rng.random((n_samples, nv))], axis=1)
        else:
            centre = np.zeros(d) if np.all(np.abs(t0) <= caps) else _chebyshev_centre(Bm, t0, caps)
            if centre is None:
                continue
            dirs = rng.normal(size=(n_samples, d))
            dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
            tau_c = t0 + Bm @ centre
            w = dirs @ Bm.T  # (S, p): torque change per unit step
            with np.errstate(divide="ignore", invalid="ignore"):
                reach = np.where(np.abs(w) > 0, (caps - np.sign(w) * tau_c) / np.abs(w), np.inf)
            t_max = np.min(reach, axis=1) * (1.0 - 1e-12)
            edge_pts = centre + dirs * t_max[:, None]
            inner = centre + dirs * (t_max * rng.random(n_samples) ** (1.0 / d))[:, None]
            U = np.concatenate([centre[None], edge_pts, inner], axis=0)
            L = np.concatenate([z_mid[None], rng.random((U.shape[0] - 1, nv))], axis=0)
            Z = np.concatenate([U, L], axis=1)
            scale = float(np.median(t_max))
        feasible[n] = True
        vals = evaluate(Z)
        bounds = [(None, None)] * d + [(0.0, 1.0)] * nv
        cons = [{"type": "ineq", "fun": torque_slack, "jac": lambda z, J=slack_jac: J}] if d > 0 else []
        for sense, sign in (("max", -1.0), ("min", 1.0)):
            order = _diverse_best(Z[:, :d], sign * vals, starts, 0.1 * scale if d else 0.0)
            best_z, best_v = Z[order[0]], vals[order[0]]
            if d + nv > 0:
                for z_start in Z[order]:
                    res = minimize(lambda z: sign * evaluate(z)[0], z_start, method="SLSQP", bounds=bounds,
                                   constraints=cons, options={"ftol": 1e-13, "maxiter": 300})
                    z = res.x
                    if d > 0 and np.any(torque_slack(z) < -BOUND_RTOL * np.max(caps)):
                        continue
                    if nv:
                        z = np.concatenate([z[:d], np.clip(z[d:], 0.0, 1.0)])
                    val = evaluate(z)[0]
                    if sign * val < sign * best_v:
                        best_z, best_v = z, val
            out[sense][0][n] = best_z[:d]
            out[sense][1][n] = best_z[d:]
    report_progress(progress, N, N, "optimising poses")
    return feasible, out


def _diverse_best(U, cost, k, separation):
    """Indices of up to ``k`` lowest-cost samples that lie at least ``separation`` apart in ``U``.

    Parameters
    ----------
    U : ndarray, shape (S, d)
        Sample points.
    cost : ndarray, shape (S,)
        Lower is better.
    k : int
        Largest number of indices.
    separation : float
        Least distance between picked samples; 0 or less picks the ``k`` best.

    Returns
    -------
    ndarray of int, shape (<= k,)
        Best first.
    """
    order = np.argsort(cost)
    picked = [order[0]]
    for i in order[1:]:
        if len(picked) == k:
            break
        if separation <= 0 or np.min(np.linalg.norm(U[picked] - U[i], axis=1)) >= separation:
            picked.append(i)
    return np.array(picked)


def _chebyshev_centre(B, t0, caps):
    """A point deep inside ``{u : |t0 + B u| <= caps}``, or None when the set is empty (linprog).

    Parameters
    ----------
    B : ndarray, shape (p, d)
        Preload basis at one pose.
    t0 : ndarray, shape (p,)
        Particular torques.
    caps : ndarray, shape (p,)
        Torque capacities.

    Returns
    -------
    ndarray, shape (d,) or None
        The Chebyshev centre of the feasible polytope (in the max-norm on torques); None if the best depth
        is below ``-1e-12 max(caps)``, i.e. the load cannot be balanced beyond round-off.
    """
    from scipy.optimize import linprog
    p, d = B.shape
    # maximise s subject to  B u + s <= caps - t0  and  -B u + s <= caps + t0
    A_ub = np.block([[B, np.ones((p, 1))], [-B, np.ones((p, 1))]])
    b_ub = np.concatenate([caps - t0, caps + t0])
    c = np.zeros(d + 1)
    c[-1] = -1.0
    res = linprog(c, A_ub=A_ub, b_ub=b_ub, bounds=[(None, None)] * d + [(None, None)], method="highs")
    if res.status != 0 or -res.fun < -1e-12 * np.max(caps):
        return None
    return res.x[:d]


# --------------------------------------------------------------------------------------------------
# public entry point
# --------------------------------------------------------------------------------------------------
def stiffness_range(config: Configuration, *, load=None, space: str = "consistent", geometric: bool = False,
                    method: str = "auto", starts: int = 4, seed: int = 0, progress=None) -> StiffnessRange:
    r"""Maximise and minimise ``ln det K_x`` at every pose of a configuration (SPEC section 6).

    At each pose the torques are ``tau = A^+T f + N u`` and every spring must stay within
    ``|gamma| <= gamma_max``; over the preload ``u`` and the VIA co-contractions this finds

    .. math::

        \min_{u, \lambda} \ln\det K_x \quad\text{and}\quad \max_{u, \lambda} \ln\det K_x, \qquad
        K_x = A^T \operatorname{diag}(k(u, \lambda)) A \; \Big(+ \sum_j \tau_j H_j\Big).

    Parameters
    ----------
    config : Configuration
        Poses with inverse kinematics solved (:func:`vsmlab.configure`).  Poses that are not
        ``config.valid`` get NaN results.
    load : array-like, shape (2,), optional
        External force on the end-effector (default zero).
    space : {"consistent", "paper"}, optional
        Preload space (SPEC section 5), default ``consistent``.
    geometric : bool, optional
        Include the load-dependent term ``sum_j tau_j H_j`` (off by default, as in the paper).
    method : {"auto", "exact", "general"}, optional
        ``auto`` (default) takes the exact path whenever it applies (see :func:`exact_path_applies`).
    starts : int, optional
        Starts per pose and extreme of the general path (default 4).
    seed : int, optional
        Seed of the general path's random starts (default 0): results are deterministic.
    progress : callable or bool, optional
        ``progress(done, total, "optimising poses")``, called by the per-pose general path. True shows a line on stderr
        (:class:`vsmlab._shared.TextProgress`); the command line draws tqdm bars.

    Returns
    -------
    StiffnessRange
        Per pose: feasibility, both extremes (``ln det K_x``, ``K_x``, torques, deflections, preload,
        residual force) and ``sv``.

    Raises
    ------
    OptionError
        For an unknown ``method`` or ``space``, ``starts`` not a positive integer, or ``method="exact"``
        where the exact path does not apply (the message says why).
    InputError
        If ``load`` is not two finite numbers.

    See Also
    --------
    exact_path_applies : When the fast exact path is taken.
    vsmlab.wssm : The mean of ``sv`` over a workspace.

    Notes
    -----
    With the geometric term a preload can make ``K_x`` indefinite (the internal forces destabilise the
    mechanism).  The minimum then reports ``ln det = -inf`` (and ``sv = inf``): the stiffness can be driven to
    zero and past it, which is the honest answer, not a failed optimisation.

    With a load the general path runs one SLSQP problem per pose and extreme (tens of milliseconds each);
    the exact path handles thousands of poses in milliseconds.

    Examples
    --------
    >>> import numpy as np
    >>> import vsmlab
    >>> cfg = vsmlab.configure(vsmlab.design("3R^RR"), [[0.0, 0.0], [0.2, 0.1]], (1, 1, 1))
    >>> rng = vsmlab.stiffness_range(cfg)
    >>> rng.method, rng.feasible
    ('exact', array([ True,  True]))
    >>> print(np.round(rng.minimum.lndet, 4), np.round(rng.maximum.lndet, 4))
    [6.9315 6.2582] [10.1188  8.0312]
    >>> print(np.round(rng.sv, 4))
    [3.1873 1.773 ]

    With one VIA and no preload space, ``sv = ln((3 pi^2 - 5) / 5)`` at every pose (SPEC erratum 9.2):

    >>> cfg = vsmlab.configure(vsmlab.design("R^2RR+R^RR"), [[0.0, 0.3]], (1, 1))
    >>> print(np.round(vsmlab.stiffness_range(cfg).sv, 4))
    [1.5937]
    """
    if isinstance(starts, bool) or not isinstance(starts, (int, np.integer)) or starts < 1:
        raise OptionError(f"starts={starts!r} must be a positive integer (starts per pose of the general path)")
    if method not in METHODS:
        raise OptionError(f"unknown method {method!r}; allowed: {', '.join(METHODS)}")
    progress = check_progress(progress)
    mech = config.mechanism
    f = as_load(load)
    sp = preload_space(config, space, f)
    ok, why = exact_path_applies(mech, sp.dim, f, geometric)
    if method == "exact" and not ok:
        raise OptionError(f"the exact path does not apply here: {why}; use method='general' or 'auto'")
    use_exact = ok and method != "general"
    N = config.n_poses
    d = sp.dim
    nv = sum(isinstance(c.joint, VIA) for c in mech.actuated)
    valid = config.valid
    sub = config.subset(valid)
    sub_space = PreloadSpace(sp.kind, sp.basis[valid], sp.particular[valid], f)
    hessians = actuated_hessians(sub) if geometric else None
    if use_exact:
        u_min, u_max = _exact(sub, sub_space)
        feas = np.ones(sub.n_poses, dtype=bool)
        # zero preload, zero co-contraction: every spring undeflected (no spring inverse needed)
        minimum = _unloaded_minimum(mech, sub, d)
        # the maximum co-contracts every VIA fully (lam = 1: both springs at gamma_max)
        maximum = _extreme(mech, sub, sub_space, u_max, np.ones((sub.n_poses, nv)), hessians)
    else:
        rng = np.random.default_rng(seed)
        feas, res = _general(sub, sub_space, hessians, int(starts), rng, progress)
        minimum, maximum = (
            _extreme(mech, sub, sub_space, np.where(feas[:, None], u, 0.0), np.where(feas[:, None], lam, 0.5),
                     hessians)
            for u, lam in (res["min"], res["max"]))
    feasible = _expand(valid, feas)  # valid and feasible
    extremes = [_scatter(e, feasible, valid, N) for e in (minimum, maximum)]
    return StiffnessRange(config.x, config.solution, sp.kind, f, bool(geometric),
                          "exact" if use_exact else "general", feasible, extremes[0], extremes[1])


def _expand(valid, sub_values):
    """Boolean array over all poses: ``sub_values`` at the ``valid`` ones, False elsewhere."""
    out = np.zeros(valid.shape, dtype=bool)
    out[valid] = sub_values
    return out


def _scatter(e: StiffnessExtreme, keep, valid, N) -> StiffnessExtreme:
    """Place results of the valid subset into arrays over all N poses, NaN elsewhere."""
    fields = {}
    for name in ("lndet", "K", "torque", "deflection", "preload", "residual_force"):
        v = getattr(e, name)
        full = np.full((N,) + v.shape[1:], np.nan)
        full[valid] = v
        full[~keep] = np.nan
        fields[name] = full
    return StiffnessExtreme(**fields)
