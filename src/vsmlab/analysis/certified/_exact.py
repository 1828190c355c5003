"""The exact path of :func:`~vsmlab.analysis.stiffness_range` (see :mod:`._range`): the minimum at ``u = 0`` and
the maximum on the boundary of the feasible set (an end of the interval in 1-D; every edge of the polygon,
sampled, refined and certified, in 2-D).
"""

from __future__ import annotations

import threading

import numpy as np

from ...errors import OptionError
from .._kinematics import Configuration
from .._minors import congruence_det, subset_minors
from .._preload import PreloadSpace, as_load
from ._intervals import interval_product

__all__ = ["EDGE_SAMPLES", "REFINE_ITERATIONS", "CERTIFY_ITERATIONS", "TABLE_RTOL", "exact_path_applies", "exact_extremes"]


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
def exact_extremes(config: Configuration, space: PreloadSpace, tol: float | None = None):
    """Preload coordinates of the minimum (``u = 0``) and of the global maximum.

    Parameters
    ----------
    config : Configuration
        Valid poses only.
    space : PreloadSpace
        At the same poses, of dimension 0, 1 or 2.
    tol : float, optional
        Certificate tolerance in ``ln det`` (default the search's, ``DEFAULT_TOLERANCE``).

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
    # here, not at the top: exact_path_applies (the cost model, the tables' planning) needs none of them, and
    # the search's modules import the compiled kernels
    from ._evaluation import spring_groups, torque_capacities
    if tol is None:
        from ._results import DEFAULT_TOLERANCE
        tol = DEFAULT_TOLERANCE
    pairs, m2 = subset_minors(A)
    groups = [(_shared_table(spring), cols) for spring, cols in spring_groups(mech)]
    if d == 1:
        # the maximum is at an end of the feasible interval; both ends are evaluated
        a = space.basis[..., 0] / torque_capacities(mech)
        t = 1.0 / np.max(np.abs(a), axis=1)
        cand = np.stack([t, -t], axis=1)  # (N, 2)
        k, _ = _table_state(groups, space.basis[:, None, :, 0] * cand[..., None])
        f = congruence_det(m2, k, pairs)
        # exact: det K grows along every ray from u = 0, so the larger end is the maximum (gap 0)
        return u_min, cand[np.arange(N), np.argmax(f, axis=1)][:, None], np.zeros(N)
    if d == 2:
        return (u_min,) + _exact_polygon_max(space, mech, groups, pairs, m2, tol)[:2]
    raise OptionError("the exact path handles preload spaces of dimension <= 2")  # pragma: no cover


#: The torque-stiffness tables of the laws used last, by law (compared by value, as the spring groups are): the
#: paper's designs each make their own law object, and equal laws have the same table, whose error bounds
#: (TorqueStiffnessTable.errors, some 65,000 Newton steps) are then measured once, not once per design.
_TABLES: dict = {}
_TABLES_LOCK = threading.Lock()
#: Tables kept at most (a table is some 200 kB); the oldest goes first.
_TABLES_KEPT = 8


def _shared_table(spring):
    """The :class:`~vsmlab.model.TorqueStiffnessTable` of ``spring``, shared by the laws equal to it."""
    with _TABLES_LOCK:
        table = _TABLES.get(spring)
    if table is None:
        table = spring.torque_stiffness_table()
        with _TABLES_LOCK:
            table = _TABLES.setdefault(spring, table)
            while len(_TABLES) > _TABLES_KEPT:
                _TABLES.pop(next(iter(_TABLES)))
    return table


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


def _exact_polygon_max(space, mech, groups, pairs, m2, tol, *, caps=None, k_cap=None):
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
        From :func:`spring_groups`, with each law's table.
    pairs, m2 : list of (int, int), ndarray, shape (N, P)
        From :func:`~vsmlab.analysis._minors.subset_minors` (pairs: this path is 2-DOF only).

    tol : float
        Certificate tolerance in ``ln det``.
    caps, k_cap : ndarray, shape (p,), optional
        The joints' torque capacities and the stiffness at them (default ``mech``'s, the laws' at
        ``gamma_max``): given, ``mech`` is not read, and ``groups`` may hold any tables with the
        :class:`~vsmlab.model.TorqueStiffnessTable` interface whose ``kappa`` is non-decreasing in ``|tau|``
        (:func:`~._faces.majorant_maximum`'s majorants).

    Returns
    -------
    u_max : ndarray, shape (N, 2)
        The maximising preload coordinates ``u``.
    gap : ndarray, shape (N,)
        The certificate: no edge interval's bound exceeds the best ``ln det`` by more (intervals are halved
        until they do not, at most :data:`CERTIFY_ITERATIONS` times).
    best : ndarray, shape (N,)
        ``det`` at ``u_max`` from the tables (so ``ln best + gap`` bounds the maximum from above).
    """
    basis = space.basis
    if caps is None:
        from ._evaluation import torque_capacities
        caps = torque_capacities(mech)
    N, p, _ = basis.shape
    # a_j = N_j / cap_j by components, laid out (p, N): every operation below runs along contiguous rows of
    # poses (with a short last axis of p joints NumPy's loops would be p long)
    a0 = np.ascontiguousarray(basis[..., 0].T) / caps[:, None]
    a1 = np.ascontiguousarray(basis[..., 1].T) / caps[:, None]
    norm = np.sqrt(a0 * a0 + a1 * a1)  # as np.linalg.norm(a, axis=-1): the sum of the two squares
    with np.errstate(divide="ignore", invalid="ignore"):
        nn = norm * norm
        u0x, u0y = a0 / nn, a1 / nn  # foot of the line a_j . u = 1
        dx, dy = -a1 / norm, a0 / norm  # its direction
    # constraint i along edge j at t = 0 (alpha) and its rate of change along the edge (beta), (i, j, N): the
    # largest and smallest over the constraints reduce the first axis
    a0i, a1i = a0[:, None, :], a1[:, None, :]
    alpha = a0i * u0x + a1i * u0y
    beta = a0i * dx + a1i * dy
    # a constraint whose rate along the edge is below 1e-14 (|a| and |direction| are O(1)) is parallel to it:
    # it then holds along the whole edge or nowhere, decided by its value at t = 0 with a 1e-12 slack
    flat = np.abs(beta) <= 1e-14
    rising = beta > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        to_lower, to_upper = (-1.0 - alpha) / beta, (1.0 - alpha) / beta
    lo = np.where(rising, to_lower, to_upper)
    hi = np.where(rising, to_upper, to_lower)
    inside = np.abs(alpha) <= 1.0 + 1e-12
    lo = np.where(flat, np.where(inside, -np.inf, np.inf), lo)
    hi = np.where(flat, np.where(inside, np.inf, -np.inf), hi)
    tlo = np.max(lo, axis=0)  # (p, N)
    thi = np.min(hi, axis=0)
    edge = (norm > 0) & np.isfinite(tlo) & np.isfinite(thi) & (tlo <= thi)
    # from here on a flat list of the E edges that exist, grouped by pose (C order of the (N, p) mask,
    # edge.T); edge (pose, j) is entry j N + pose of the (p, N) arrays
    pose, j = np.divmod(np.flatnonzero(edge.T), p)
    at = j * N + pose
    tlo, thi = np.take(tlo, at), np.take(thi, at)
    u0x, u0y, dx, dy = np.take(u0x, at), np.take(u0y, at), np.take(dx, at), np.take(dy, at)  # (E,)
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
    # From here the per-edge arrays of the p - 1 free joints are joint-major, (p - 1, E): each joint's row is
    # contiguous, so the sums over joints and pairs below are whole-row operations.  Every value is computed
    # by the same floating-point operations, in the same order, as the edge-major form would (the sums over
    # joints run from the first joint to the last, as NumPy's sum over a short last axis does).  Each row is
    # gathered from the flat (N, p) and (N, P) arrays: the torques along an edge, tau0 + t dtau, of each free
    # joint, and its minors
    b0, b1 = np.ascontiguousarray(basis[..., 0]).ravel(), np.ascontiguousarray(basis[..., 1]).ravel()
    m2_flat, P = np.ascontiguousarray(m2).ravel(), m2.shape[1]
    tau0, dtau = np.empty((p - 1, pose.size)), np.empty((p - 1, pose.size))
    m2_cross = np.empty((p - 1, pose.size))
    for f in range(p - 1):
        row = pose * p + cols[:, f]
        bf0, bf1 = np.take(b0, row), np.take(b1, row)
        tau0[f] = bf0 * u0x + bf1 * u0y
        dtau[f] = bf0 * dx + bf1 * dy
        m2_cross[f] = np.take(m2_flat, pose * P + cross_q[j, f])
    m2_sub = np.empty((len(sub_pairs), pose.size))
    for q in range(len(sub_pairs)):
        m2_sub[q] = np.take(m2_flat, pose * P + sub_q[j, q])
    if k_cap is None:
        k_cap = np.array([float(c.joint.spring.stiffness(c.joint.spring.gamma_max)) for c in mech.actuated])
    k_cap = np.asarray(k_cap, dtype=float)[j]
    spring_of = np.empty(p, dtype=np.intp)
    for g, (_, gcols) in enumerate(groups):
        spring_of[gcols] = g
    col_group = np.ascontiguousarray(spring_of[cols].T)  # (p - 1, E)

    def rows(e):
        """The per-edge data of edges ``e`` (None: every edge): torques, rates, minors, joint j's stiffness
        and the law of each free joint."""
        if e is None:
            return tau0, dtau, m2_sub, m2_cross, k_cap, col_group
        # np.take along the edges: a few times faster than x[:, e] on these (rows, E) arrays
        return (np.take(tau0, e, axis=1), np.take(dtau, e, axis=1), np.take(m2_sub, e, axis=1),
                np.take(m2_cross, e, axis=1), np.take(k_cap, e), np.take(col_group, e, axis=1))

    def stiffness(g_of, tau):
        """Joint stiffness kappa and d kappa / d tau of the free joints at torques tau, (p - 1, C[, S]);
        g_of, (p - 1, C), is the law of each."""
        if len(groups) == 1:
            return groups[0][0](tau)
        k = np.empty_like(tau)
        dk = np.empty_like(tau)
        if tau.ndim == 3:
            g_of = g_of[..., None]
        for g, (table, _) in enumerate(groups):
            m = np.broadcast_to(g_of == g, tau.shape)
            k[m], dk[m] = table(tau[m])
        return k, dk

    def stiffness_value(g_of, tau):
        """kappa alone (the first result of stiffness, bit for bit) of the free joints at torques tau."""
        if len(groups) == 1:
            return groups[0][0].value(tau)
        k = np.empty_like(tau)
        if tau.ndim == 3:
            g_of = g_of[..., None]
        for g, (table, _) in enumerate(groups):
            m = np.broadcast_to(g_of == g, tau.shape)
            k[m] = table.value(tau[m])
        return k

    def weighted_sum(x, w):
        """sum_i x_i w_i over the free joints, from the first to the last."""
        acc = x[0] * w[0]
        for i in range(1, x.shape[0]):
            acc += x[i] * w[i]
        return acc

    def det_and_slope(r, k, dk):
        """The determinant and its rate along the edge from the free joints' k and rates dk, (p - 1, C[, S]),
        of the edges whose rows are r."""
        _, _, ms, mc, kc, _ = r
        if k.ndim == 3:
            ms, mc, kc = ms[..., None], mc[..., None], kc[:, None]
        D = kc * weighted_sum(k, mc)
        dD = kc * weighted_sum(dk, mc) if dk is not None else None
        for q, (a, b) in enumerate(sub_pairs):
            term = k[a] * k[b]
            term *= ms[q]
            D += term
            if dk is not None:
                term = dk[a] * k[b]
                term += k[a] * dk[b]
                term *= ms[q]
                dD += term
        return D, dD

    def slope_only(r, k, dk):
        """The rate of det along the edge alone: the second result of det_and_slope, bit for bit (2-D k)."""
        _, _, ms, mc, kc, _ = r
        dD = kc * weighted_sum(dk, mc)
        for q, (a, b) in enumerate(sub_pairs):
            term = dk[a] * k[b]
            term += k[a] * dk[b]
            term *= ms[q]
            dD += term
        return dD

    def slope_at(r, t):
        """The derivative of det along the edge at parameter t, for the edges of rows r."""
        k, dk = stiffness(r[5], r[0] + t * r[1])
        dk *= r[1]
        return slope_only(r, k, dk)

    S = EDGE_SAMPLES
    every = np.arange(pose.size)
    whole = rows(None)
    t = tlo[:, None] + (thi - tlo)[:, None] * np.linspace(0.0, 1.0, S)  # (E, S)
    tau_s = tau0[:, :, None] + t * dtau[:, :, None]  # (p - 1, E, S)
    # the values at every sample; the slopes (which decide where a local maximum lies) only at the ends of
    # the intervals that can hold one above the best sample, below
    k = stiffness_value(col_group, tau_s)
    D = det_and_slope(whole, k, None)[0]  # (E, S)

    # best sample of every pose: the sample's det, edge and parameter
    s_best = np.argmax(D, axis=1)
    cand_D = D[every, s_best]
    cand_t = t[every, s_best]
    cand_e = every
    best_D = np.full(N, -np.inf)
    np.maximum.at(best_D, pose, cand_D)

    # intervals that hold a local maximum and whose upper bound beats the best sample of their pose
    ub = det_and_slope(whole, np.maximum(k[:, :, :-1], k[:, :, 1:]), None)[0]  # (E, S - 1)
    # an interval is refined only if its bound beats the best sample by more than round-off (1e-14 relative)
    c_e, c_s = np.nonzero(ub > best_D[pose][:, None] * (1.0 + 1e-14))
    # and if the slope of det along the edge goes from + to - across it: the slopes at the ends of those
    # intervals (a few per cent of the samples), each as the whole array's would be (the same operations on
    # the same values, sample by sample)
    # (samples by their flat index e S + s)
    c_at = c_e * S + c_s
    ends = np.zeros(t.size, dtype=bool)
    ends[c_at] = True
    ends[c_at + 1] = True
    at_ends = np.flatnonzero(ends)
    r_ends = rows(at_ends // S)
    k_n, dk_n = stiffness(r_ends[5], np.take(tau_s.reshape(p - 1, -1), at_ends, axis=1))
    dk_n *= r_ends[1]
    dD = np.full(t.size, np.nan)
    dD[at_ends] = slope_only(r_ends, k_n, dk_n)
    del tau_s, k_n, dk_n
    rise = (dD[c_at] > 0) & (dD[c_at + 1] <= 0)
    e_idx, s_idx = c_e[rise], c_s[rise]
    if e_idx.size:
        refined = rows(e_idx)
        left, right = t[e_idx, s_idx], t[e_idx, s_idx + 1]
        left_0, right_0 = left.copy(), right.copy()
        g_left, g_right = dD[c_at[rise]], dD[c_at[rise] + 1]
        side = np.zeros(left.shape)
        root = left
        for _ in range(REFINE_ITERATIONS):
            with np.errstate(divide="ignore", invalid="ignore"):
                root = (left * g_right - right * g_left) / (g_right - g_left)
            root = np.where(np.isfinite(root), np.clip(root, left, right), 0.5 * (left + right))
            g_root = slope_at(refined, root)
            go_right = g_root > 0  # the maximum lies to the right of root
            left = np.where(go_right, root, left)
            g_left = np.where(go_right, g_root, np.where(side < 0, 0.5 * g_left, g_left))
            right = np.where(go_right, right, root)
            g_right = np.where(go_right, np.where(side > 0, 0.5 * g_right, g_right), g_root)
            side = np.where(go_right, 1.0, -1.0)
        # the det at the refined maxima (its value also splits their intervals below)
        k_r = stiffness_value(refined[5], refined[0] + root * refined[1])
        D_r = det_and_slope(refined, k_r, None)[0]
        cand_D = np.concatenate([cand_D, D_r])
        cand_t = np.concatenate([cand_t, root])
        cand_e = np.concatenate([cand_e, e_idx])
    # certificate: every sample interval's bound (each joint at the larger |tau| of its two ends) must be within
    # tol of the best det of its pose; intervals whose bound is not are halved, their midpoints evaluated
    best_D = np.full(N, -np.inf)
    np.maximum.at(best_D, pose[cand_e], cand_D)
    # The intervals are listed with their edge, ends, dets at the ends and bound, and the joint stiffnesses
    # at their ends as indices of samples (e S + s) and, past E S, of refined roots (only the open ones need
    # those values).  An interval whose bound is at most its pose's best det is closed and is dropped (see the
    # loop below), so only the others are listed: some 14 % of Table 1's, in the order of the whole list (the
    # sample intervals in C order, then the halves of the split ones).
    n_samples = k[0].size
    k_samples = k.reshape(p - 1, -1)  # a view: (p - 1, E S)
    ub_scaled = ub * (1.0 + TABLE_RTOL)
    listed = ~(ub_scaled <= best_D[pose][:, None])  # NaN stays listed, as the loop's test would keep it
    if e_idx.size:
        listed[e_idx, s_idx] = False  # split at their refined maxima below
    iv_e, iv_s = np.nonzero(listed)
    seg_e = iv_e
    seg_a, seg_b = t[iv_e, iv_s], t[iv_e, iv_s + 1]
    end_a = iv_e * S + iv_s
    end_b = end_a + 1
    seg_D_a, seg_D_b = D[iv_e, iv_s], D[iv_e, iv_s + 1]
    seg_ub = ub_scaled[iv_e, iv_s]
    k_roots = None

    def end_stiffness(ends):
        """The free joints' stiffness at interval ends ``ends`` (sample or root indices), (p - 1, C)."""
        out = np.empty((p - 1, ends.size))
        at_sample = ends < n_samples
        out[:, at_sample] = np.take(k_samples, ends[at_sample], axis=1)
        if k_roots is not None:
            out[:, ~at_sample] = np.take(k_roots, ends[~at_sample] - n_samples, axis=1)
        return out

    def chord_bound(e, ta, tb, Da, Db):
        """A second bound of det on intervals [ta, tb] of edges e: the larger end value plus the chord term
        (b - a)(D'max - D'min)/4, with D' enclosed by interval arithmetic on the enclosures of each law's
        table (TorqueStiffnessTable.enclosure: the same table as the values, NumPy only)."""
        r = rows(e)
        tau_e, dtau_e, ms, mc, kc, g_of = r
        tau_a = tau_e + ta * dtau_e
        tau_b = tau_e + tb * dtau_e
        lo_t, hi_t = np.minimum(tau_a, tau_b), np.maximum(tau_a, tau_b)
        if len(groups) == 1:  # one law for every joint: one call
            klo, khi, slo, shi = groups[0][0].enclosure(lo_t, hi_t)
        else:
            klo = np.empty(lo_t.shape)
            khi, slo, shi = np.empty_like(klo), np.empty_like(klo), np.empty_like(klo)
            for g, (table, _) in enumerate(groups):
                m = g_of == g
                if np.any(m):
                    klo[m], khi[m], slo[m], shi[m] = table.enclosure(lo_t[m], hi_t[m])
        dk_lo, dk_hi = _times_point(slo, shi, dtau_e)  # d k / d t
        d_lo, d_hi = _times_point(dk_lo, dk_hi, mc)
        d_lo, d_hi = kc * _row_sum(d_lo), kc * _row_sum(d_hi)
        # with every stiffness bound positive and every slope bound finite, [d] * [k] has its least product at
        # d's lower end and its largest at d's upper one (rounding is monotone): the two products of each end,
        # the same values as interval_product's four
        by_k = bool(np.all(klo > 0)) and bool(np.all(np.isfinite(dk_lo))) and bool(np.all(np.isfinite(dk_hi)))
        for q, (a, b) in enumerate(sub_pairs):
            if by_k:
                x = _times_positive(dk_lo[a], dk_hi[a], klo[b], khi[b])
                y = _times_positive(dk_lo[b], dk_hi[b], klo[a], khi[a])
            else:
                x = interval_product(dk_lo[a], dk_hi[a], klo[b], khi[b])
                y = interval_product(klo[a], khi[a], dk_lo[b], dk_hi[b])
            d_lo = d_lo + (x[0] + y[0]) * ms[q]
            d_hi = d_hi + (x[1] + y[1]) * ms[q]
        chord = np.maximum(Da, Db) + 0.25 * (tb - ta) * (d_hi - d_lo)
        # where det is monotone on the interval its larger end is its maximum, exactly
        return np.where(d_lo >= 0, Db, np.where(d_hi <= 0, Da, chord))

    if e_idx.size:
        # split the intervals that held a refined local maximum at it: each half is then monotone up to it
        k_roots = k_r
        at_root = n_samples + np.arange(e_idx.size, dtype=np.intp)
        k_left, k_right = k[:, e_idx, s_idx], k[:, e_idx, s_idx + 1]
        # the other intervals' bounds are those computed above; only the two halves of each split one are new
        h_e = np.concatenate([e_idx, e_idx])
        h_ub = det_and_slope(rows(h_e), np.maximum(np.concatenate([k_left, k_r], axis=1),
                                                   np.concatenate([k_r, k_right], axis=1)), None)[0]
        h_ub = h_ub * (1.0 + TABLE_RTOL)
        h = ~(h_ub <= best_D[pose[h_e]])
        seg_e = np.concatenate([seg_e, h_e[h]])
        seg_a = np.concatenate([seg_a, np.concatenate([left_0, root])[h]])
        seg_b = np.concatenate([seg_b, np.concatenate([root, right_0])[h]])
        end_a = np.concatenate([end_a, np.concatenate([e_idx * S + s_idx, at_root])[h]])
        end_b = np.concatenate([end_b, np.concatenate([at_root, e_idx * S + s_idx + 1])[h]])
        seg_D_a = np.concatenate([seg_D_a, np.concatenate([D[e_idx, s_idx], D_r])[h]])
        seg_D_b = np.concatenate([seg_D_b, np.concatenate([D_r, D[e_idx, s_idx + 1]])[h]])
        seg_ub = np.concatenate([seg_ub, h_ub[h]])
    settled = np.full(N, -np.inf)
    k_a = k_b = None  # the ends' stiffness of the open intervals, from the second round on
    for _ in range(CERTIFY_ITERATIONS):
        # an interval whose bound is at most the best det of its pose is closed (log is monotone and tol > 0),
        # and its bound cannot raise the gap at the end, max(settled, best_D) with best_D only growing: it is
        # dropped here, which spares most intervals the logs below (86 % of them on Table 1's first round)
        seg_pose = pose[seg_e]
        best_here = best_D[seg_pose]
        above = ~(seg_ub <= best_here)  # NaN stays, as the test below would keep it
        if not np.all(above):
            seg_e, seg_a, seg_b, seg_ub, best_here = (seg_e[above], seg_a[above], seg_b[above], seg_ub[above],
                                                      best_here[above])
            seg_pose = seg_pose[above]
            seg_D_a, seg_D_b = seg_D_a[above], seg_D_b[above]
            if k_a is None:
                end_a, end_b = end_a[above], end_b[above]
            else:
                k_a, k_b = np.compress(above, k_a, axis=1), np.compress(above, k_b, axis=1)
        open_ = np.log(seg_ub) > np.log(best_here) + tol
        # the chord bound costs more: only where the monotone bound leaves an interval open
        if np.any(open_):
            tight = chord_bound(seg_e[open_], seg_a[open_], seg_b[open_], seg_D_a[open_], seg_D_b[open_])
            seg_ub[open_] = np.minimum(seg_ub[open_], tight * (1.0 + TABLE_RTOL))
            open_[open_] = np.log(seg_ub[open_]) > np.log(best_D[seg_pose[open_]]) + tol
        np.maximum.at(settled, seg_pose[~open_], seg_ub[~open_])
        if not np.any(open_):
            seg_e = seg_e[:0]
            break
        if k_a is None:
            k_a, k_b = end_stiffness(end_a[open_]), end_stiffness(end_b[open_])
        else:
            k_a, k_b = np.compress(open_, k_a, axis=1), np.compress(open_, k_b, axis=1)
        seg_e, seg_a, seg_b = seg_e[open_], seg_a[open_], seg_b[open_]
        seg_D_a, seg_D_b = seg_D_a[open_], seg_D_b[open_]
        mid = 0.5 * (seg_a + seg_b)
        r = rows(seg_e)
        k_m = stiffness_value(r[5], r[0] + mid * r[1])
        D_m = det_and_slope(r, k_m, None)[0]
        cand_D = np.concatenate([cand_D, D_m])
        cand_t = np.concatenate([cand_t, mid])
        cand_e = np.concatenate([cand_e, seg_e])
        np.maximum.at(best_D, seg_pose[open_], D_m)
        seg_e = np.concatenate([seg_e, seg_e])
        seg_a, seg_b = np.concatenate([seg_a, mid]), np.concatenate([mid, seg_b])
        k_a, k_b = np.concatenate([k_a, k_m], axis=1), np.concatenate([k_m, k_b], axis=1)
        seg_D_a, seg_D_b = np.concatenate([seg_D_a, D_m]), np.concatenate([D_m, seg_D_b])
        seg_ub = det_and_slope(rows(seg_e), np.maximum(k_a, k_b), None)[0] * (1.0 + TABLE_RTOL)
    else:
        np.maximum.at(settled, pose[seg_e], seg_ub)
    # the best candidate of every pose, the first of equal ones: best_D is the largest candidate of each pose,
    # so it is the first candidate that equals it (what a stable sort by pose and decreasing det would take
    # first); a NaN among a pose's candidates makes best_D NaN, and the sort, which puts NaN last, decides
    cand_pose = pose[cand_e]
    if np.isnan(best_D).any():
        order = np.lexsort((-cand_D, cand_pose))
        first = order[np.r_[True, cand_pose[order][1:] != cand_pose[order][:-1]]]
    else:
        hits = np.flatnonzero(cand_D == best_D[cand_pose])
        first = np.full(N, cand_D.size)  # past every candidate: a pose without one keeps it
        np.minimum.at(first, cand_pose[hits], hits)
        first = first[first < cand_D.size]
    u_max = np.zeros((N, 2))
    e_best = cand_e[first]
    u_max[cand_pose[first], 0] = u0x[e_best] + cand_t[first] * dx[e_best]
    u_max[cand_pose[first], 1] = u0y[e_best] + cand_t[first] * dy[e_best]
    with np.errstate(divide="ignore", invalid="ignore"):
        gap = np.maximum(np.log(np.maximum(settled, best_D)) - np.log(best_D), 0.0)
    return u_max, np.where(np.isfinite(gap), gap, 0.0), best_D


def _times_point(lo, hi, w):
    """``[lo, hi] * w`` for a point ``w``: interval_product(lo, hi, w, w) bit for bit (its four products are
    two pairs of equal ones, and the minimum and maximum of equal values are those values)."""
    a, b = lo * w, hi * w
    return np.minimum(a, b), np.maximum(a, b)


def _times_positive(lo, hi, klo, khi):
    """``[lo, hi] * [klo, khi]`` for finite ``lo <= hi`` and ``0 < klo <= khi``: the values of interval_product
    (its other two products lie between these)."""
    return np.minimum(lo * klo, lo * khi), np.maximum(hi * klo, hi * khi)


def _row_sum(x):
    """The sum over the first axis (the free joints), from the first row to the last: what NumPy's sum over
    a short last axis gives in the edge-major layout, bit for bit."""
    acc = x[0].copy()
    for i in range(1, x.shape[0]):
        acc += x[i]
    return acc
