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
    feasible polygon (vertices included), by a sample of each edge refined where the slope changes sign,
    then certified: every edge interval whose bound (each joint stiffness at the larger end torque, and a
    chord bound from slope enclosures) exceeds the best value by more than the tolerance is halved.
``general`` (certified branch and bound, vectorised over poses)
    For loads, the geometric term, any spring law (stiffening, softening, measured), VIAs inside a preload
    space and preload spaces of dimension up to 4: :mod:`vsmlab.analysis._branch_and_bound`.

Both report, per pose and extreme, a bound of the true extreme and the gap to the value found.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .._constants import POINT_CLASSES  # its one definition, dependency-free (io writes the class names too)
from .._shared import check_progress, report_progress
from ..errors import OptionError
from ..model import VIA
from ._branch_and_bound import DEFAULT_TOLERANCE, BranchAndBoundResult, branch_and_bound, interval_product
from ._joint_tables import joint_tables, kappa_table, via_optimum
from ._kinematics import Configuration, actuated_hessians
from ._preload import PreloadSpace, as_load, net_force, preload_space
from ._minors import congruence, congruence_det, lndet_spd, subset_minors

__all__ = ["StiffnessExtreme", "StiffnessRange", "stiffness_range", "exact_path_applies", "METHODS", "POINT_CLASSES",
           "point_classes"]


#: The optimisation paths by name (see the module docstring); ``auto`` takes ``exact`` whenever it applies.
METHODS = ("auto", "exact", "general")
#: Samples per polygon edge in the exact 2-D search, endpoints (the polygon's vertices) included.  On all
#: 75,848 grid poses (N = 201) of 2R^R^R and 4R^RR, both geometries, 5 already match a 360-ray boundary scan
#: refined locally (3 do not: 5e-4 below it); 7 keeps a margin.
EDGE_SAMPLES = 7
#: Illinois (regula falsi) iterations on the slope of ``det K`` in an interval that holds a local maximum.
#: Over the 2-D cells of Table 1, 4 iterations come within 1e-11 and 5 within 1e-14 of 40; 8 keeps a margin.
REFINE_ITERATIONS = 8
#: Halvings of the edge intervals whose bound is not yet within the tolerance of the best value (each halves
#: an interval: 40 take it to 1e-12 of the edge, far below the tolerance).
CERTIFY_ITERATIONS = 40
#: Relative error of the Hermite tables of ``kappa`` (below 1e-10 for the paper's law, tested): the edge
#: bounds are raised by it so that they stay bounds.
TABLE_RTOL = 1e-9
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
    K : ndarray, shape (N, m, m)
        Cartesian stiffness (``m = 2``; ``m = 3`` for a platform, the orientation last).
    torque : ndarray, shape (N, p)
        Net joint torques of the actuated coordinates.
    deflection : ndarray, shape (N, n_springs)
        Spring deflections in the order of ``Mechanism.spring_labels``.
    preload : ndarray, shape (N, d)
        Preload coordinates ``u``.
    residual_force : ndarray, shape (N, m)
        ``A^T tau - f``: the net end-effector force the torques leave unbalanced (zero for the
        consistent preload space; the ``paper`` space generally leaves one).
    bound : ndarray, shape (N,)
        Certificate: an upper bound of the true maximum, or a lower bound of the true minimum, of
        ``ln det K_x`` (equal to ``lndet`` where the extreme is known exactly).
    gap : ndarray, shape (N,)
        ``|bound - lndet|``: the true extreme lies within it (0 where known exactly).
    """

    lndet: np.ndarray
    K: np.ndarray
    torque: np.ndarray
    deflection: np.ndarray
    preload: np.ndarray
    residual_force: np.ndarray
    bound: np.ndarray = None
    gap: np.ndarray = None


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
        The preload (and co-contraction) that minimises / maximises ``ln det K_x`` at each pose, each with
        its certificate (``bound``, ``gap``).
    certified : ndarray of bool, shape (N,)
        Both extremes are certified to within the tolerance (or proved infeasible, or proved unstable).
    valid : ndarray of bool, shape (N,)
        The pose is in the workspace of the solution (``config.valid``); the others have NaN results.
    stable : ndarray of bool, shape (N,)
        A feasible preload gives a positive definite ``K_x`` (always where feasible without the geometric
        term).  A feasible pose that is not stable is *unstable*: no preload holds it, both extremes'
        ``lndet`` are ``-inf`` and their ``K``, torques and preloads NaN; ``certified`` says whether the
        search proved it (every box of the feasible set bounded away from positive definiteness).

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
    certified: np.ndarray = None
    stable: np.ndarray = None
    valid: np.ndarray = None

    @property
    def unstable(self) -> np.ndarray:
        """Feasible poses where no preload gives a positive definite ``K_x``, shape (N,) of bool."""
        return self.feasible & ~self.stable

    @property
    def unbounded(self) -> np.ndarray:
        """Stable poses whose minimum is ``-inf`` (``sv = +inf``): the preload can drive ``K_x`` to the
        stability boundary, shape (N,) of bool."""
        return self.stable & np.isneginf(self.minimum.lndet)

    @property
    def point_class(self) -> np.ndarray:
        """Each pose's class as an index into :data:`POINT_CLASSES`, shape (N,) of int8: ``finite`` (``sv``
        finite: averaged by ``wssm``), ``unbounded``, ``unstable``, ``infeasible``; -1 outside the workspace."""
        return point_classes(self.feasible, self.stable, self.minimum.lndet, self.maximum.lndet,
                             self.valid)

    @property
    def gap(self) -> np.ndarray:
        """The larger of the two extremes' gaps at each pose, shape (N,): ``sv`` is within it."""
        return np.fmax(self.minimum.gap, self.maximum.gap)

    @property
    def sv(self) -> np.ndarray:
        r"""Stiffness variation ``sv = ln det K_max - ln det K_min`` at each pose (SPEC section 7).

        .. math:: sv(x) = \ln\det K_{x,\max} - \ln\det K_{x,\min}

        One meaning of "undefined", everywhere (possible only with the geometric term): ``sv = +inf`` where
        the minimum is ``-inf`` (:attr:`unbounded`: some admissible preloads drive ``K_x`` to the stability
        boundary, so ``det K_x`` falls to 0), and NaN where no preload gives a positive definite ``K_x`` at all
        (:attr:`unstable`: both extremes ``-inf``).  NaN also marks an infeasible pose (``feasible`` False)
        and a pose outside the workspace; :attr:`point_class` tells the four cases apart.  ``vsmlab point`` prints the same (``sv = inf (undefined: K_x not positive definite ...)``)
        and writes ``null`` with ``"positive_definite": false`` in JSON.
        """
        with np.errstate(invalid="ignore"):  # -inf - -inf: an unstable pose, NaN as documented
            return self.maximum.lndet - self.minimum.lndet


def point_classes(feasible, stable, lndet_min, lndet_max, valid=None) -> np.ndarray:
    """The class of every pose (an index into :data:`POINT_CLASSES`) from its range's per-pose arrays.

    Parameters
    ----------
    feasible, stable : ndarray of bool, shape (N,)
        As in :class:`StiffnessRange`.
    lndet_min, lndet_max : ndarray, shape (N,)
        The extremes' ``ln det K_x``.
    valid : ndarray of bool, shape (N,), optional
        Poses in the workspace (default all): the others get -1.

    Returns
    -------
    ndarray of int8, shape (N,)
        0 ``finite``, 1 ``unbounded``, 2 ``unstable``, 3 ``infeasible``, -1 outside the workspace.  The classes
        partition the workspace points: their counts add up to the number of points.
    """
    feasible = np.asarray(feasible, dtype=bool)
    stable = feasible if stable is None else np.asarray(stable, dtype=bool) & feasible
    finite = stable & np.isfinite(lndet_min) & np.isfinite(lndet_max)
    code = np.full(feasible.shape, 3, dtype=np.int8)
    code[feasible] = 2
    code[stable] = 1
    code[finite] = 0
    if valid is not None:
        code[~np.asarray(valid, dtype=bool)] = -1
    return code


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


def exact_path_applies(mech, space_dim: int, load, geometric: bool, dofs: int | None = None) -> tuple:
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
    dofs : int, optional
        End-effector degrees of freedom: 2, or 3 for a platform (its exact path needs a preload space of
        dimension at most 1); default the mechanism's (``mech.dof``).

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
    if dofs is None:
        dofs = mech.dof
    if np.any(as_load(load, dofs) != 0):
        return False, "a load is applied"
    if geometric:
        return False, "the geometric stiffness term is included"
    if not all(c.joint.spring.is_stiffening for c in mech.actuated):
        return False, "a spring's stiffness is not non-decreasing in |gamma|"
    if space_dim > 2:
        return False, f"the preload space has dimension {space_dim} > 2"
    if dofs == 3 and space_dim > 1:
        return False, f"a platform's preload space has dimension {space_dim} > 1"
    if mech.has_via and space_dim > 0:
        return False, "a VIA joint lies in a preload space"
    return True, ""


# --------------------------------------------------------------------------------------------------
# exact path
# --------------------------------------------------------------------------------------------------
def _exact(config: Configuration, space: PreloadSpace, tol: float = DEFAULT_TOLERANCE):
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
    gap : ndarray, shape (N,)
        Certificate of the maximum: the true ``ln det`` maximum is at most this above the one of ``u_max``.
    """
    mech = config.mechanism
    A = config.A
    N = A.shape[0]
    d = space.dim
    u_min = np.zeros((N, d))
    if d == 0 or N == 0:
        return u_min, np.zeros((N, d)), np.zeros(N)
    pairs, m2 = subset_minors(A)
    groups = [(spring.torque_stiffness_table(), cols) for spring, cols in _spring_groups(mech)]
    if d == 1:
        # the maximum is at an end of the feasible interval; both ends are evaluated
        a = space.basis[..., 0] / _caps(mech)
        t = 1.0 / np.max(np.abs(a), axis=1)
        cand = np.stack([t, -t], axis=1)  # (N, 2)
        k, _ = _table_state(groups, space.basis[:, None, :, 0] * cand[..., None])
        f = congruence_det(m2, k, pairs)
        # exact: det K grows along every ray from u = 0, so the larger end is the maximum (gap 0)
        return u_min, cand[np.arange(N), np.argmax(f, axis=1)][:, None], np.zeros(N)
    if d == 2:
        return (u_min,) + _exact_polygon_max(space, mech, groups, pairs, m2, tol)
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


def _exact_polygon_max(space, mech, groups, pairs, m2, tol):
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
        From :func:`~vsmlab.analysis._minors.subset_minors` (pairs: this path is 2-DOF only).

    tol : float
        Certificate tolerance in ``ln det``.

    Returns
    -------
    u_max : ndarray, shape (N, 2)
        The maximising preload coordinates ``u``.
    gap : ndarray, shape (N,)
        The certificate: no edge interval's bound exceeds the best ``ln det`` by more (intervals are halved
        until they do not, at most :data:`CERTIFY_ITERATIONS` times).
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
        left_0, right_0 = left.copy(), right.copy()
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
    # certificate: every sample interval's bound (each joint at the larger |tau| of its two ends) must be within
    # tol of the best det of its pose; intervals whose bound is not are halved, their midpoints evaluated
    best_D = np.full(N, -np.inf)
    np.maximum.at(best_D, pose[cand_e], cand_D)
    seg_e = np.repeat(every, S - 1)
    seg_a, seg_b = t[:, :-1].ravel(), t[:, 1:].ravel()
    k_a, k_b = k[:, :-1, :].reshape(-1, p - 1), k[:, 1:, :].reshape(-1, p - 1)
    free_tables = joint_tables(mech)[0]  # SEAs only on this path: one kappa table per joint

    def chord_bound(e, ta, tb, Da, Db):
        """A second bound of det on intervals [ta, tb] of edges e: the larger end value plus the chord term
        (b - a)(D'max - D'min)/4, with D' enclosed by interval arithmetic on the tables' enclosures."""
        tau_a = tau0[e] + ta[:, None] * dtau[e]
        tau_b = tau0[e] + tb[:, None] * dtau[e]
        lo_t, hi_t = np.minimum(tau_a, tau_b), np.maximum(tau_a, tau_b)
        jc = cols[e]  # the free joints of each edge, (C, p - 1)
        if all(t is free_tables[0] for t in free_tables):  # one law for every joint: one call
            klo, khi, slo, shi = free_tables[0].bounds(lo_t, hi_t)
        else:
            klo = np.empty(lo_t.shape)
            khi, slo, shi = np.empty_like(klo), np.empty_like(klo), np.empty_like(klo)
            for i in range(p):
                m = jc == i
                if np.any(m):
                    klo[m], khi[m], slo[m], shi[m] = free_tables[i].bounds(lo_t[m], hi_t[m])
        dk_lo, dk_hi = interval_product(slo, shi, dtau[e], dtau[e])  # d k / d t
        ms, mc, kc = m2_sub[e], m2_cross[e], k_cap[e]
        d_lo, d_hi = interval_product(dk_lo, dk_hi, mc, mc)
        d_lo, d_hi = kc * d_lo.sum(axis=-1), kc * d_hi.sum(axis=-1)
        for q, (a, b) in enumerate(sub_pairs):
            x = interval_product(dk_lo[:, a], dk_hi[:, a], klo[:, b], khi[:, b])
            y = interval_product(klo[:, a], khi[:, a], dk_lo[:, b], dk_hi[:, b])
            d_lo = d_lo + (x[0] + y[0]) * ms[:, q]
            d_hi = d_hi + (x[1] + y[1]) * ms[:, q]
        chord = np.maximum(Da, Db) + 0.25 * (tb - ta) * (d_hi - d_lo)
        # where det is monotone on the interval its larger end is its maximum, exactly
        return np.where(d_lo >= 0, Db, np.where(d_hi <= 0, Da, chord))

    seg_D_a, seg_D_b = D[:, :-1].ravel(), D[:, 1:].ravel()
    if e_idx.size:
        # split the intervals that held a refined local maximum at it: each half is then monotone up to it
        sel = e_idx * (S - 1) + s_idx
        k_r, _ = stiffness(e_idx, tau0[e_idx] + root[:, None] * dtau[e_idx])
        D_r = det_and_slope(e_idx, k_r, None)[0]
        keep = np.ones(seg_e.size, dtype=bool)
        keep[sel] = False
        seg_e = np.concatenate([seg_e[keep], e_idx, e_idx])
        seg_a = np.concatenate([seg_a[keep], left_0, root])
        seg_b = np.concatenate([seg_b[keep], root, right_0])
        k_a = np.concatenate([k_a[keep], k[e_idx, s_idx], k_r])
        k_b = np.concatenate([k_b[keep], k_r, k[e_idx, s_idx + 1]])
        seg_D_a = np.concatenate([seg_D_a[keep], D[e_idx, s_idx], D_r])
        seg_D_b = np.concatenate([seg_D_b[keep], D_r, D[e_idx, s_idx + 1]])
        ub_flat = det_and_slope(seg_e, np.maximum(k_a, k_b), None)[0]
    else:
        ub_flat = ub.ravel()
    seg_ub = ub_flat * (1.0 + TABLE_RTOL)
    settled = np.full(N, -np.inf)
    for _ in range(CERTIFY_ITERATIONS):
        open_ = np.log(seg_ub) > np.log(best_D[pose[seg_e]]) + tol
        # the chord bound costs more: only where the monotone bound leaves an interval open
        if np.any(open_):
            tight = chord_bound(seg_e[open_], seg_a[open_], seg_b[open_], seg_D_a[open_], seg_D_b[open_])
            seg_ub[open_] = np.minimum(seg_ub[open_], tight * (1.0 + TABLE_RTOL))
            open_[open_] = np.log(seg_ub[open_]) > np.log(best_D[pose[seg_e[open_]]]) + tol
        np.maximum.at(settled, pose[seg_e[~open_]], seg_ub[~open_])
        if not np.any(open_):
            seg_e = seg_e[:0]
            break
        seg_e, seg_a, seg_b, k_a, k_b = seg_e[open_], seg_a[open_], seg_b[open_], k_a[open_], k_b[open_]
        seg_D_a, seg_D_b = seg_D_a[open_], seg_D_b[open_]
        mid = 0.5 * (seg_a + seg_b)
        k_m, _ = stiffness(seg_e, tau0[seg_e] + mid[:, None] * dtau[seg_e])
        D_m = det_and_slope(seg_e, k_m, None)[0]
        cand_D = np.concatenate([cand_D, D_m])
        cand_t = np.concatenate([cand_t, mid])
        cand_e = np.concatenate([cand_e, seg_e])
        np.maximum.at(best_D, pose[seg_e], D_m)
        seg_e = np.concatenate([seg_e, seg_e])
        seg_a, seg_b = np.concatenate([seg_a, mid]), np.concatenate([mid, seg_b])
        k_a, k_b = np.concatenate([k_a, k_m]), np.concatenate([k_m, k_b])
        seg_D_a, seg_D_b = np.concatenate([seg_D_a, D_m]), np.concatenate([D_m, seg_D_b])
        seg_ub = det_and_slope(seg_e, np.maximum(k_a, k_b), None)[0] * (1.0 + TABLE_RTOL)
    else:
        np.maximum.at(settled, pose[seg_e], seg_ub)
    # the best candidate of every pose: sort by pose, then by decreasing det, and take the first
    cand_pose = pose[cand_e]
    order = np.lexsort((-cand_D, cand_pose))
    first = order[np.r_[True, cand_pose[order][1:] != cand_pose[order][:-1]]]
    u_max = np.zeros((N, 2))
    e_best = cand_e[first]
    u_max[cand_pose[first]] = u0[e_best] + cand_t[first][:, None] * direction[e_best]
    with np.errstate(divide="ignore", invalid="ignore"):
        gap = np.maximum(np.log(np.maximum(settled, best_D)) - np.log(best_D), 0.0)
    return u_max, np.where(np.isfinite(gap), gap, 0.0)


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
    via_index = {j: v for v, j in enumerate(j for j, c in enumerate(mech.actuated) if isinstance(c.joint, VIA))}

    def split(j, joint, tj):  # co-contraction lam in [0, 1] across the feasible interval of gamma_1
        lo, hi = joint.cocontraction_interval(np.clip(tj, -joint.torque_capacity(), joint.torque_capacity()))
        g1 = lo + lam[..., via_index[j]] * (hi - lo)
        return g1, joint.antagonist(tj, g1)

    gamma, k = _joint_state(mech, tau, split)
    K = congruence(A, k)
    if hessians is not None:
        K = K + np.einsum("nsp,npij->nsij", tau, hessians)
        K = 0.5 * (K + np.swapaxes(K, -1, -2))
    return tau, gamma, K, lndet_spd(K)


def _joint_state(mech, tau, split):
    """Spring deflections and joint stiffnesses at joint torques ``tau`` (..., p).

    An SEA's deflection is ``s^-1(tau)``; a VIA's two deflections come from ``split(j, joint, tau_j)``.

    Returns
    -------
    gamma : ndarray, shape (..., n_springs)
    k : ndarray, shape (..., p)
    """
    cols, k_cols = [], []
    for j, c in enumerate(mech.actuated):
        spring = c.joint.spring
        tj = tau[..., j]
        if isinstance(c.joint, VIA):
            g1, g2 = split(j, c.joint, tj)
            cols += [g1, g2]
            k_cols.append(spring.stiffness(g1) + spring.stiffness(g2))
        else:
            g = spring.inverse(tj, clip=True)
            cols.append(g)
            k_cols.append(spring.stiffness(g))
    return np.stack(cols, axis=-1), np.stack(k_cols, axis=-1)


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
    K = congruence(config.A, np.broadcast_to(k0, (N, 1, k0.size)))[:, 0]
    return StiffnessExtreme(lndet_spd(K), K, np.zeros((N, mech.p)), np.zeros((N, len(mech.spring_labels))),
                            np.zeros((N, d)), np.zeros((N, config.A.shape[-1])))


def _extreme(mech, config, space, u, lam, hessians):
    """The :class:`StiffnessExtreme` of one preload choice ``u`` (N, d) and co-contraction ``lam`` (N, v)."""
    tau, gamma, K, ld = _evaluate(mech, config.A, space.basis, space.particular, u[:, None], lam[:, None], hessians)
    tau, gamma, K, ld = tau[:, 0], gamma[:, 0], K[:, 0], ld[:, 0]
    resid = net_force(config.A, tau) - space.load
    return StiffnessExtreme(ld, K, tau, gamma, u, resid)


# --------------------------------------------------------------------------------------------------
# certified path (branch and bound)
# --------------------------------------------------------------------------------------------------
def _certified(config, space, hessians, tol, progress):
    """Both extremes by the certified branch and bound (:mod:`vsmlab.analysis._branch_and_bound`).

    Returns
    -------
    feasible : ndarray of bool, shape (N,)
    extremes : dict
        ``extremes["min"]``, ``extremes["max"]``: :class:`StiffnessExtreme` at the N poses.
    certified : ndarray of bool, shape (N,)
    stable : ndarray of bool, shape (N,)
        A feasible preload with a positive definite ``K_x`` was found (always, without the geometric term).
    """
    mech = config.mechanism
    N = config.n_poses
    d = space.dim
    for_max, for_min, caps = joint_tables(mech)
    out = {}
    feasible = np.ones(N, dtype=bool)
    certified = np.ones(N, dtype=bool)
    stable = None
    # the maximum first: where it finds no positive definite K_x the pose is unstable, and where it finds one the
    # minimum is -inf as soon as its own search meets a feasible point whose K_x is not positive definite
    for step, (sense, tables) in enumerate((("max", for_max), ("min", for_min))):
        report_progress(progress, step, 2, "extremes")
        if d == 0:
            u = np.zeros((N, 0))
            ok = np.all(np.abs(space.particular) <= caps * (1.0 + BOUND_RTOL), axis=1)
            e = _choice(mech, config, space, u, sense, hessians, tables, tol)
            # the only feasible point: SEAs are exact there, VIAs' co-contractions are bounded by their tables'
            # enclosures; where a table's enclosure is too wide (near a kink of its optimum) the gap says so
            value, bound = e.lndet, e.bound
            searched = np.ones(N, dtype=bool)  # nothing to search: no budget to run out of
        else:
            # the maximum: searched on the faces of F and inside it apart, since the faces' searches (one
            # dimension less) settle the extremes on faces and vertices, where most maxima are, far sooner than
            # a box search of F can (4R^RR under (0, -5), N = 201: 0.37 s against 0.83 s; with the geometric
            # term 0.72 s against 2.9 s; 5 and 6 legs 1.5x and 1.8x), and inside F only critical points remain.
            # Without a load the maximum lies on the faces alone (radially monotone).
            if sense == "max" and d >= 2 and _radially_monotone(mech, space, hessians):
                res = _boundary_max(config.A, space.basis, caps, tables, tol)
            elif sense == "max" and d >= 2:
                res = _split_max(config.A, space.basis, space.particular, caps, tables, tol, hessians)
            else:
                res = branch_and_bound(config.A, space.basis, space.particular, caps, tables, sense=sense,
                                       hessians=hessians, tol=tol,
                                       known_pd=stable if sense == "min" and hessians is not None else None)
            ok = res.feasible
            u = np.where(ok[:, None], res.u, 0.0)
            e = _choice(mech, config, space, u, sense, hessians, tables, tol)
            # the exact value at the incumbent (tables agree to ~1e-10); an unbounded minimum stays -inf (its
            # witness u is a feasible point whose K_x is not positive definite)
            value = np.where(np.isneginf(res.value), -np.inf, e.lndet)
            bound = res.bound
            searched = res.certified
        with np.errstate(invalid="ignore"):
            gap = np.where(np.isneginf(value) & np.isneginf(bound), 0.0, np.abs(bound - value))
        cert = searched & ((gap <= tol * (1.0 + 1e-6)) | ~ok)
        out[sense] = StiffnessExtreme(value, e.K, e.torque, e.deflection, u, e.residual_force, bound, gap)
        if sense == "max":
            # ln det K_x is -inf on the whole feasible set only where no preload gives a positive definite K_x;
            # the maximum's bound -inf proves it (gap 0), a finite bound leaves it open (not certified)
            stable = ok & np.isfinite(value)
            max_cert = cert
        feasible &= ok
        certified &= cert
    unstable = feasible & ~stable
    if np.any(unstable):
        # no admissible preload: both extremes are undefined (ln det -inf, no K_x, no preload), and the
        # maximum's certificate is the pose's (the minimum searched an empty admissible set)
        mx = out["max"]
        for sense in ("max", "min"):
            ext = out[sense]
            nan_rows = {name: np.where(unstable.reshape((-1,) + (1,) * (getattr(ext, name).ndim - 1)), np.nan,
                                       getattr(ext, name))
                        for name in ("K", "torque", "deflection", "preload", "residual_force")}
            out[sense] = replace(ext, lndet=np.where(unstable, -np.inf, ext.lndet),
                                 bound=np.where(unstable, mx.bound, ext.bound),
                                 gap=np.where(unstable, mx.gap, ext.gap), **nan_rows)
        certified = np.where(unstable, max_cert, certified)
    report_progress(progress, 2, 2, "extremes")
    return feasible, out, certified, stable


def _radially_monotone(mech, space, hessians) -> bool:
    """Whether ``ln det K_x`` is non-decreasing along every ray from ``u = 0`` (its maximum then lies on the
    boundary of ``F``): no load, no geometric term, SEAs only, stiffening laws (``|tau_j(t u)| = t |tau_j(u)|``
    and ``det`` is non-decreasing in every ``k_j``, each non-decreasing in ``|tau_j|``)."""
    # no load is tau_0 = A^+T f = 0 (rays then start where every joint torque is 0)
    return (hessians is None and not np.any(space.particular) and not mech.has_via
            and all(c.joint.spring.is_stiffening for c in mech.actuated))


def _boundary_max(A, basis, caps, tables, tol):
    """The certified maximum of a radially monotone problem (:func:`_radially_monotone`) over the faces of F.

    The maximum lies on the boundary of ``F``, the union of its faces ``tau_j = +-cap_j``, and by the
    central symmetry of the objective (even laws) on the faces ``tau_j = +cap_j`` alone
    (:func:`_faces_extreme`).

    Returns
    -------
    BranchAndBoundResult
        Over the N poses, ``u`` in the original coordinates.
    """
    return _faces_extreme(A, basis, np.zeros(basis.shape[:2]), caps, tables, tol, "max", signs=(1.0,))


def _faces_extreme(A, basis, tau0, caps, tables, tol, sense, hessians=None, signs=(1.0, -1.0)):
    """The certified extreme of ``ln det K_x`` over the faces ``tau_j = s cap_j`` of F (``d >= 2``).

    Face ``(j, s)`` is ``u = u_js + T_j v`` (``T_j`` an orthonormal basis of ``N_j``'s complement,
    ``tau_j(u_js) = s cap_j``), a problem of dimension ``d - 1`` in which joint ``j`` holds ``s cap_j``; the
    faces of all poses (``p`` per sign in ``signs``) are searched in one batch, sharing each pose's
    incumbent, and each pose keeps its best face (its bound: the most optimistic of its faces' bounds).

    Returns
    -------
    BranchAndBoundResult
        Over the N poses, ``u`` in the original coordinates.
    """
    N, p, d = basis.shape
    n = basis
    nn = np.sum(n * n, axis=-1)  # (N, p)
    M = np.concatenate([n[..., None], np.broadcast_to(np.eye(d), (N, p, d, d))], axis=-1)
    Q, _ = np.linalg.qr(M.reshape(N * p, d, d + 1))
    T = Q[:, :, 1:d].reshape(N, p, d, d - 1)
    F = p * len(signs)
    T = np.concatenate([T] * len(signs), axis=1)  # (N, F, d, d - 1): the faces of each sign in turn
    target = np.concatenate([s * np.broadcast_to(caps, (N, p)) for s in signs], axis=1)  # (N, F)
    joint = np.tile(np.arange(p), len(signs))
    n2, nn2 = n[:, joint], nn[:, joint]
    with np.errstate(divide="ignore", invalid="ignore"):
        u0 = n2 * ((target - tau0[:, joint]) / nn2)[..., None]  # (N, F, d): the foot of the face on its normal
    face_basis = np.einsum("nqd,njde->njqe", basis, T)  # (N, F faces, p joints, d - 1)
    face_tau0 = tau0[:, None, :] + np.einsum("nqd,njd->njq", basis, u0)  # (N, F, p)
    rows = np.arange(F)
    face_tau0[:, rows, joint] = target  # exactly at the bound (the product carries round-off)
    face_basis[:, rows, joint, :] = 0.0
    ok = np.isfinite(nn2) & (nn2 > 0) & np.all(np.isfinite(face_tau0), axis=-1)
    H = None if hessians is None else np.repeat(hessians, F, axis=0)
    res = branch_and_bound(np.repeat(A, F, axis=0), face_basis.reshape(N * F, p, d - 1),
                           np.where(ok[..., None], face_tau0, np.nan).reshape(N * F, p), caps, tables,
                           sense=sense, tol=tol, hessians=H, group_size=F)
    sign = 1.0 if sense == "max" else -1.0
    value = res.value.reshape(N, F)
    found = res.feasible.reshape(N, F) & np.isfinite(value)
    score = np.where(found, sign * value, -np.inf)
    j = np.argmax(score, axis=1)
    at = np.arange(N)
    v = res.u.reshape(N, F, d - 1)[at, j]
    u = u0[at, j] + np.einsum("nde,ne->nd", T[at, j], v)
    bound = sign * np.max(np.where(res.feasible.reshape(N, F), sign * res.bound.reshape(N, F), -np.inf), axis=1)
    best = sign * score[at, j]
    feasible = np.any(found, axis=1)
    with np.errstate(invalid="ignore"):
        gap = np.where(feasible, np.abs(bound - best), np.nan)
    certified = np.all(res.certified.reshape(N, F), axis=1)
    return BranchAndBoundResult(np.where(feasible, best, np.nan), np.where(feasible[:, None], u, np.nan), bound,
                                gap, feasible, certified, res.boxes)


def _split_max(A, basis, tau0, caps, tables, tol, hessians=None):
    """The certified maximum as the better of the faces' (:func:`_faces_extreme`) and the interior's.

    A maximum inside F is a critical point, so the interior search drops every box whose gradient enclosure
    excludes 0 (``interior_only``), whichever bounds it touches, starting from the faces' best point; the
    bound is the larger of the two.  (The minimum lies mostly inside F, where this split only adds the faces'
    searches: 0.32 s against 0.28 s for 4R^RR under (0, -5), N = 201.)
    """
    faces = _faces_extreme(A, basis, tau0, caps, tables, tol, "max", hessians)
    inner = branch_and_bound(A, basis, tau0, caps, tables, sense="max", hessians=hessians, tol=tol,
                             interior_only=True, incumbent=(faces.value, faces.u))
    # NaN: nothing feasible found there; -inf: feasible, but no positive definite K_x
    better = ~np.isnan(inner.value) & (np.isnan(faces.value) | (inner.value > faces.value))
    value = np.where(better, inner.value, faces.value)
    u = np.where(better[:, None], inner.u, faces.u)
    bound = np.fmax(inner.bound, faces.bound)
    feasible = faces.feasible | inner.feasible
    with np.errstate(invalid="ignore"):
        gap = np.where(feasible, np.abs(bound - value), np.nan)
    gap = np.where(np.isneginf(value) & np.isneginf(bound), 0.0, gap)
    return BranchAndBoundResult(value, u, bound, gap, feasible, faces.certified & inner.certified,
                                faces.boxes + inner.boxes)


#: Samples of a VIA's co-contraction in the first search of :func:`_choice`; a pose whose result is not within
#: :data:`_VIA_CHECK_RTOL` of the VIA's table enclosure is searched again with the full
#: :data:`~vsmlab.analysis._joint_tables._VIA_SAMPLES` (the tables are built from those).
_VIA_QUICK_SAMPLES = 33
#: The table enclosures of the paper's law are some 1e-12 wide (relative) away from the optimum's kinks.
_VIA_CHECK_RTOL = 1e-10


def _choice(mech, config, space, u, sense, hessians, tables=None, tol=DEFAULT_TOLERANCE):
    """The exact stiffness of preload ``u`` (N, d) with every VIA at its best co-contraction for ``sense``.

    SEAs: ``gamma = s^-1(tau)``.  VIAs: the first spring's torque that maximises or minimises the joint
    stiffness at the joint's net torque (:func:`~vsmlab.analysis._joint_tables.via_optimum`).

    With ``tables`` (the joint tables of ``sense``, :func:`~vsmlab.analysis._joint_tables.joint_tables`) a
    VIA's co-contraction is searched with :data:`_VIA_QUICK_SAMPLES` samples first and again with all where
    the stiffness found is not within :data:`_VIA_CHECK_RTOL` of the table's far enclosure (the true optimum
    lies inside the enclosure, so a stiffness that close to its far end is that close to the optimum).
    ``result.bound`` is then an upper (``max``) or lower (``min``) bound of ``ln det K_x`` over the
    co-contractions at this ``u``: the VIAs' enclosures for their stiffnesses, or where an enclosure is wider
    than a VIA's share of ``tol``, the co-contraction's own certificate (``via_optimum(certify=True)``).
    """
    tau = space.particular + np.einsum("npd,nd->np", space.basis, u)
    tau = np.where(np.isfinite(tau), tau, 0.0)  # poses without a feasible point: their results are NaN anyway
    caps = _caps(mech)
    tau = np.clip(tau, -caps, caps)
    far_end = {}
    n_via = sum(isinstance(c.joint, VIA) for c in mech.actuated)

    def split(j, joint, tj):  # the co-contraction with the largest (smallest) stiffness at this torque
        kt = kappa_table(joint.spring)
        if tables is None:
            _, t1, _ = via_optimum(kt, tj, sense, certify=False)
        else:
            g, t1, _ = via_optimum(kt, tj, sense, certify=False, samples=_VIA_QUICK_SAMPLES)
            glo, ghi, _, _ = tables[j].bounds(tj, tj)
            far = ghi if sense == "max" else glo
            again = np.flatnonzero(np.abs(far - g) > _VIA_CHECK_RTOL * np.abs(g))
            if again.size:
                g_again, t1_again, _ = via_optimum(kt, tj[again], sense, certify=False)
                t1, g = t1.copy(), g.copy()
                t1[again], g[again] = t1_again, g_again
            # ln det K_x moves by at most sum_j |ln(k_far_j / k_j)| (each Cauchy-Binet term is a product of
            # distinct k_j): where a table's enclosure alone would leave more than this VIA's share of the
            # tolerance (near a kink of the optimum), the co-contraction's own certificate bounds it
            with np.errstate(divide="ignore", invalid="ignore"):
                wide = np.flatnonzero(np.abs(np.log(far / g)) > tol / n_via)
            if wide.size:
                g_w, t1_w, seg = via_optimum(kt, tj[wide], sense)
                t1, far = t1.copy(), far.copy()
                t1[wide] = t1_w
                far[wide] = np.minimum(far[wide], seg) if sense == "max" else np.maximum(far[wide], seg)
            far_end[j] = far
        g1 = joint.spring.inverse(t1, clip=True)
        g2 = joint.spring.inverse(t1 - np.abs(tj), clip=True)
        flip = tj < 0
        return np.where(flip, -g1, g1), np.where(flip, -g2, g2)

    def stiffness(k):  # K_x of joint stiffnesses k (N, p) at the torques tau
        K = congruence(config.A, k[:, None, :])[:, 0]
        if hessians is not None:
            K = K + np.einsum("np,npij->nij", tau, hessians)
            K = 0.5 * (K + np.swapaxes(K, -1, -2))
        return K

    gamma, k = _joint_state(mech, tau, split)
    K = stiffness(k)
    lndet = lndet_spd(K)
    bound = np.full(tau.shape[0], np.nan)
    if tables is not None:
        # det K_x is monotone in every joint stiffness (on positive definite K_x with the geometric term), so
        # the VIAs' far enclosures bound it; an SEA's stiffness is exact at its torque
        k_far = k.copy()
        for j, far in far_end.items():
            k_far[:, j] = np.maximum(far, k[:, j]) if sense == "max" else np.minimum(far, k[:, j])
        lndet_far = lndet_spd(stiffness(k_far))
        bound = np.maximum(lndet_far, lndet) if sense == "max" else np.minimum(lndet_far, lndet)
    resid = net_force(config.A, tau) - space.load
    e = np.full(tau.shape[0], np.nan)
    return StiffnessExtreme(lndet, K, tau, gamma, u, resid, bound, e)


# --------------------------------------------------------------------------------------------------
# public entry point
# --------------------------------------------------------------------------------------------------
def stiffness_range(config: Configuration, *, load=None, space: str = "consistent", geometric: bool = False,
                    method: str = "auto", starts: int = 4, seed: int = 0, progress=None,
                    tol: float = DEFAULT_TOLERANCE) -> StiffnessRange:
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
    load : array-like, shape (m,), optional
        External force on the end-effector (default zero); a platform takes ``(fx, fy[, mz])``.
    space : {"consistent", "paper"}, optional
        Preload space (SPEC section 5), default ``consistent``.
    geometric : bool, optional
        Include the load-dependent term ``sum_j tau_j H_j`` (off by default, as in the paper).
    method : {"auto", "exact", "general"}, optional
        ``auto`` (default) takes the exact path whenever it applies (see :func:`exact_path_applies`);
        ``general`` is the certified branch and bound (:mod:`vsmlab.analysis._branch_and_bound`), which
        handles every case.
    starts, seed : int, optional
        Ignored: they set the random starts of the per-pose SLSQP path that the branch and bound replaced
        (kept so that existing calls still work; the results are deterministic either way).
    progress : callable or bool, optional
        ``progress(done, total, "extremes")`` around the general path's two searches. True shows a line on
        stderr (:class:`vsmlab._shared.TextProgress`); the command line draws tqdm bars.
    tol : float, optional
        Certificate tolerance: the gap in ``ln det K_x`` at which the searches stop (default 1e-6).  Each
        extreme reports its ``bound`` and ``gap``; ``certified`` is False where a pose's search ran out of its
        budget before the gap closed.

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
    mechanism).  The minimum then reports ``ln det = -inf`` (and ``sv = +inf``): the stiffness can be driven to
    zero and past it, which is the honest answer, not a failed optimisation.  This is the one meaning of an
    undefined ``sv`` (see :attr:`StiffnessRange.sv`): ``-inf`` / ``+inf``, never a NaN for a feasible pose whose
    maximum is positive definite; ``vsmlab point`` says "sv = inf (undefined: K_x not positive definite at the
    min)" and writes ``null`` with ``"positive_definite": false`` in JSON, which has no infinities.

    The exact path (zero load, stiffening laws, no geometric term, preload dimension <= 2, no VIA in a
    preload space) handles thousands of poses in milliseconds; its 2-D maximum halves edge intervals until
    their bounds certify it.  Every other case takes the certified branch and bound: about a millisecond
    per pose and extreme for a 2-D preload space under a load, more for 3-D and 4-D spaces.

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
    if isinstance(tol, bool) or not isinstance(tol, (int, float)) or not (0 < tol < 1):
        raise OptionError(f"tol={tol!r} must be a number in (0, 1): the certificate's gap in ln det K_x")
    progress = check_progress(progress)
    mech = config.mechanism
    f = as_load(load, config.A.shape[-1])
    sp = preload_space(config, space, f)
    ok, why = exact_path_applies(mech, sp.dim, f, geometric, dofs=config.A.shape[-1])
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
        u_min, u_max, gap_max = _exact(sub, sub_space, tol)
        feas = np.ones(sub.n_poses, dtype=bool)
        # zero preload, zero co-contraction: every spring undeflected (no spring inverse needed)
        minimum = _unloaded_minimum(mech, sub, d)
        minimum = replace(minimum, bound=minimum.lndet, gap=np.zeros(sub.n_poses))
        # the maximum co-contracts every VIA fully (lam = 1: both springs at gamma_max)
        maximum = _extreme(mech, sub, sub_space, u_max, np.ones((sub.n_poses, nv)), hessians)
        maximum = replace(maximum, bound=maximum.lndet + gap_max, gap=gap_max)
        cert = gap_max <= tol * (1.0 + 1e-6)
        stab = feas  # A^T diag(k) A with every k > 0 and A of full column rank: positive definite
    else:
        feas, res, cert, stab = _certified(sub, sub_space, hessians, tol, progress)
        minimum, maximum = res["min"], res["max"]
    feasible = _expand(valid, feas)  # valid and feasible
    extremes = [_scatter(e, feasible, valid, N) for e in (minimum, maximum)]
    certified = np.zeros(N, dtype=bool)
    certified[valid] = cert
    certified[~valid] = True  # nothing to optimise at a pose outside the workspace
    stable = _expand(valid, feas & stab)
    return StiffnessRange(config.x, config.solution, sp.kind, f, bool(geometric),
                          "exact" if use_exact else "general", feasible, extremes[0], extremes[1], certified,
                          stable, np.asarray(valid, dtype=bool).copy())


def _expand(valid, sub_values):
    """Boolean array over all poses: ``sub_values`` at the ``valid`` ones, False elsewhere."""
    out = np.zeros(valid.shape, dtype=bool)
    out[valid] = sub_values
    return out


def _scatter(e: StiffnessExtreme, keep, valid, N) -> StiffnessExtreme:
    """Place results of the valid subset into arrays over all N poses, NaN elsewhere."""
    fields = {}
    for name in ("lndet", "K", "torque", "deflection", "preload", "residual_force", "bound", "gap"):
        v = getattr(e, name)
        full = np.full((N,) + v.shape[1:], np.nan)
        full[valid] = v
        full[~keep] = np.nan
        fields[name] = full
    return StiffnessExtreme(**fields)
