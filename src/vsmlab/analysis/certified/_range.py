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
    space and preload spaces of dimension up to 4: :mod:`vsmlab.analysis.certified._driver`.

Both report, per pose and extreme, a bound of the true extreme and the gap to the value found.
"""

from __future__ import annotations

from dataclasses import fields, replace

import numpy as np

from ..._shared import check_progress
from ...errors import OptionError
from ...model import VIA
from .._kinematics import Configuration, actuated_hessians
from .._preload import PreloadSpace, as_load, preload_space
from ._evaluation import extreme_at, unloaded_minimum
from ._exact import exact_extremes, exact_path_applies
from ._results import DEFAULT_TOLERANCE, POINT_CLASSES, StiffnessExtreme, StiffnessRange, point_classes

__all__ = ["StiffnessExtreme", "StiffnessRange", "stiffness_range", "exact_path_applies", "METHODS", "POINT_CLASSES",
           "point_classes"]


#: The optimisation paths by name (see the module docstring); ``auto`` takes ``exact`` whenever it applies.
METHODS = ("auto", "exact", "general")


# --------------------------------------------------------------------------------------------------
# public entry point
# --------------------------------------------------------------------------------------------------
def stiffness_range(config: Configuration, *, load=None, space: str = "consistent", geometric: bool = False,
                    method: str = "auto", starts: int = 4, seed: int = 0, progress=None,
                    tol: float = DEFAULT_TOLERANCE, workers: int = 1) -> StiffnessRange:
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
        ``general`` is the certified branch and bound (:mod:`vsmlab.analysis.certified._driver`), which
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
    workers : int, optional
        Forked worker processes that share the poses of the general path (default 1: this process alone;
        :func:`vsmlab.analysis._pool.share_poses`).  Every pose's search is its own, so the result is the same,
        bit for bit, for any count; the exact path, poses the cost model puts under 0.5 s on one core, and
        platforms that cannot fork (not Linux) run in this process.  From a program whose other threads hold
        locks (a server), keep 1.

    Returns
    -------
    StiffnessRange
        Per pose: feasibility, both extremes (``ln det K_x``, ``K_x``, torques, deflections, preload,
        residual force) and ``sv``.

    Raises
    ------
    OptionError
        For an unknown ``method`` or ``space``, ``starts`` or ``workers`` not a positive integer, or
        ``method="exact"`` where the exact path does not apply (the message says why).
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
    if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or workers < 1:
        raise OptionError(f"workers={workers!r} must be a positive integer: the worker processes")
    progress = check_progress(progress)
    mech = config.mechanism
    f = as_load(load, config.A.shape[-1])
    sp = preload_space(config, space, f)
    ok, why = exact_path_applies(mech, sp.dim, f, geometric, dofs=config.A.shape[-1])
    if method == "exact" and not ok:
        raise OptionError(f"the exact path does not apply here: {why}; use method='general' or 'auto'")
    use_exact = ok and method != "general"
    if workers > 1 and not use_exact:
        shared = _in_processes(config, int(workers), progress, sp.kind, f, load=load, space=space,
                               geometric=geometric, method=method, tol=tol)
        if shared is not None:
            return shared
    N = config.n_poses
    d = sp.dim
    nv = sum(isinstance(c.joint, VIA) for c in mech.actuated)
    valid = config.valid
    every = bool(np.all(valid))  # a workspace's poses are all valid: no subset to take, nothing to scatter
    sub = config if every else config.subset(valid)  # read only here; the results are new arrays
    sub_space = sp if every else PreloadSpace(sp.kind, sp.basis[valid], sp.particular[valid], f)
    hessians = actuated_hessians(sub) if geometric else None
    if use_exact:
        u_min, u_max, gap_max = exact_extremes(sub, sub_space, tol)
        feas = np.ones(sub.n_poses, dtype=bool)
        # zero preload, zero co-contraction: every spring undeflected (no spring inverse needed)
        minimum = unloaded_minimum(mech, sub, d)
        minimum = replace(minimum, bound=minimum.lndet, gap=np.zeros(sub.n_poses))
        # the maximum co-contracts every VIA fully (lam = 1: both springs at gamma_max)
        maximum = extreme_at(mech, sub, sub_space, u_max, np.ones((sub.n_poses, nv)), hessians)
        maximum = replace(maximum, bound=maximum.lndet + gap_max, gap=gap_max)
        cert = gap_max <= tol * (1.0 + 1e-6)
        stab = feas  # A^T diag(k) A with every k > 0 and A of full column rank: positive definite
    else:
        from ._faces import certified_extremes  # here: the search imports the compiled kernels (Numba)
        feas, res, cert, stab = certified_extremes(sub, sub_space, hessians, tol, progress)
        minimum, maximum = res["min"], res["max"]
    feasible = _expand(valid, feas)  # valid and feasible
    extremes = [_scatter(e, feasible, valid, N, every and bool(np.all(feas))) for e in (minimum, maximum)]
    certified = np.zeros(N, dtype=bool)
    certified[valid] = cert
    certified[~valid] = True  # nothing to optimise at a pose outside the workspace
    stable = _expand(valid, feas & stab)
    return StiffnessRange(config.x, config.solution, sp.kind, f, bool(geometric),
                          "exact" if use_exact else "general", feasible, extremes[0], extremes[1], certified,
                          stable, np.asarray(valid, dtype=bool).copy())


#: The fields of a :class:`StiffnessExtreme`, in order.
_EXTREME_FIELDS = tuple(f.name for f in fields(StiffnessExtreme))


def _in_processes(config: Configuration, workers: int, progress, kind: str, f, **kwargs):
    """:func:`stiffness_range`'s general path with its poses shared among ``workers`` forked processes
    (:func:`vsmlab.analysis._pool.share_poses`), or None where that does not apply.  ``kind``, ``f``: the
    preload space's name and the load, as the caller resolved them; ``progress`` counts ``"stiffness poses"``.

    Every pose's search is its own (its budget, its closed forms, the maximum's verdict that the minimum reads),
    so the blocks' results put back in place are one batch's, bit for bit.  The kernels and the joint tables
    are loaded before the fork.
    """
    from .._pool import share_poses
    from ._cost import estimate_seconds

    mech = config.mechanism
    n_valid = int(np.count_nonzero(config.valid))
    if n_valid == 0:
        return None
    cost = estimate_seconds([(mech, 1)], 0, kwargs["load"], kwargs["geometric"], poses=n_valid, cores=1)

    def block(rows):
        r = stiffness_range(config.subset(rows), **kwargs)
        return (r.feasible, r.certified, r.stable, r.valid,
                *(getattr(e, f) for e in (r.minimum, r.maximum) for f in _EXTREME_FIELDS))

    def before_fork():
        from ._kernels import load_kernels
        from ._tables import joint_tables
        joint_tables(mech)
        load_kernels(control=False)  # the ln det range's kernels only

    columns = share_poses(block, config.valid, workers, estimate=cost.seconds, before_fork=before_fork,
                          progress=progress, what="stiffness poses")
    if columns is None:
        return None
    feasible, certified, stable, valid, *fields = columns
    n = len(_EXTREME_FIELDS)
    minimum = StiffnessExtreme(**dict(zip(_EXTREME_FIELDS, fields[:n])))
    maximum = StiffnessExtreme(**dict(zip(_EXTREME_FIELDS, fields[n:])))
    return StiffnessRange(config.x, config.solution, kind, f, bool(kwargs["geometric"]), "general", feasible,
                          minimum, maximum, certified, stable, valid)


def _expand(valid, sub_values):
    """Boolean array over all poses: ``sub_values`` at the ``valid`` ones, False elsewhere."""
    out = np.zeros(valid.shape, dtype=bool)
    out[valid] = sub_values
    return out


def _scatter(e: StiffnessExtreme, keep, valid, N, every: bool = False) -> StiffnessExtreme:
    """Place results of the valid subset into arrays over all N poses, NaN elsewhere.

    ``every``: all N poses are valid and kept, so each field is a float copy of its own array (a copy, as
    where poses are left out: two fields may share one array, e.g. the exact minimum's bound and lndet).
    """
    fields = {}
    for name in _EXTREME_FIELDS:
        v = getattr(e, name)
        if every:
            fields[name] = np.array(v, dtype=float, order="C")
            continue
        full = np.full((N,) + v.shape[1:], np.nan)
        full[valid] = v
        full[~keep] = np.nan
        fields[name] = full
    return StiffnessExtreme(**fields)
