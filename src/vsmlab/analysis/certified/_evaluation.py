"""A preload choice evaluated exactly: joint torques, spring deflections, ``K_x`` and ``ln det K_x`` (both paths).

Both paths of :func:`~vsmlab.analysis.stiffness_range` find preload coordinates ``u``; what is reported at them
(torques, deflections, ``K_x``, a VIA's co-contraction) is computed here from the springs, not from the tables.
"""

from __future__ import annotations

import numpy as np

from ...model import VIA
from .._minors import congruence, lndet_spd
from .._preload import net_force
from ._results import DEFAULT_TOLERANCE, StiffnessExtreme

__all__ = ["BOUND_RTOL", "spring_groups", "torque_capacities", "evaluate_preloads", "joint_state", "unloaded_minimum", "extreme_at", "via_choice"]


#: Relative slack on the torque bounds when checking feasibility of a candidate: SLSQP satisfies its
#: inequality constraints only to about its tolerance times the torque scale, and torques at ``s(gamma_max)``
#: are recomputed through ``s^-1``; 1e-9 absorbs both and is far below any meaningful violation.
BOUND_RTOL = 1e-9


# --------------------------------------------------------------------------------------------------
# joint stiffness as a function of joint torque
# --------------------------------------------------------------------------------------------------
def spring_groups(mech):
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


def torque_capacities(mech):
    """Torque capacity of every actuated joint, shape (p,): ``s(gamma_max)``, twice that for a VIA."""
    return np.array([c.joint.torque_capacity() for c in mech.actuated])


# --------------------------------------------------------------------------------------------------
# evaluation of a preload choice (shared by both paths)
# --------------------------------------------------------------------------------------------------
def evaluate_preloads(mech, A, space_basis, t0, u, lam, hessians=None):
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

    gamma, k = joint_state(mech, tau, split)
    K = congruence(A, k)
    if hessians is not None:
        K = K + np.einsum("nsp,npij->nsij", tau, hessians)
        K = 0.5 * (K + np.swapaxes(K, -1, -2))
    return tau, gamma, K, lndet_spd(K)


def joint_state(mech, tau, split):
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


def unloaded_minimum(mech, config, d):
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


def extreme_at(mech, config, space, u, lam, hessians):
    """The :class:`StiffnessExtreme` of one preload choice ``u`` (N, d) and co-contraction ``lam`` (N, v)."""
    tau, gamma, K, ld = evaluate_preloads(mech, config.A, space.basis, space.particular, u[:, None], lam[:, None], hessians)
    tau, gamma, K, ld = tau[:, 0], gamma[:, 0], K[:, 0], ld[:, 0]
    resid = net_force(config.A, tau) - space.load
    return StiffnessExtreme(ld, K, tau, gamma, u, resid)


#: Samples of a VIA's co-contraction in the first search of :func:`via_choice`; a pose whose result is not within
#: :data:`_VIA_CHECK_RTOL` of the VIA's table enclosure is searched again with the full
#: :data:`~vsmlab.analysis.certified._tables._VIA_SAMPLES` (the tables are built from those).
_VIA_QUICK_SAMPLES = 33
#: The table enclosures of the paper's law are some 1e-12 wide (relative) away from the optimum's kinks.
_VIA_CHECK_RTOL = 1e-10


def via_choice(mech, config, space, u, sense, hessians, tables=None, tol=DEFAULT_TOLERANCE):
    """The exact stiffness of preload ``u`` (N, d) with every VIA at its best co-contraction for ``sense``.

    SEAs: ``gamma = s^-1(tau)``.  VIAs: the first spring's torque that maximises or minimises the joint
    stiffness at the joint's net torque (:func:`~vsmlab.analysis.certified._tables.via_optimum`).

    With ``tables`` (the joint tables of ``sense``, :func:`~vsmlab.analysis.certified._tables.joint_tables`) a
    VIA's co-contraction is searched with :data:`_VIA_QUICK_SAMPLES` samples first and again with all where
    the stiffness found is not within :data:`_VIA_CHECK_RTOL` of the table's far enclosure (the true optimum
    lies inside the enclosure, so a stiffness that close to its far end is that close to the optimum).
    ``result.bound`` is then an upper (``max``) or lower (``min``) bound of ``ln det K_x`` over the
    co-contractions at this ``u``: the VIAs' enclosures for their stiffnesses, or where an enclosure is wider
    than a VIA's share of ``tol``, the co-contraction's own certificate (``via_optimum(certify=True)``).
    """
    from ._tables import kappa_table, via_optimum  # here: the tables import the compiled kernels (Numba)
    tau = space.particular + np.einsum("npd,nd->np", space.basis, u)
    tau = np.where(np.isfinite(tau), tau, 0.0)  # poses without a feasible point: their results are NaN anyway
    caps = torque_capacities(mech)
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

    gamma, k = joint_state(mech, tau, split)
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
