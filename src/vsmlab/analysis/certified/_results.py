"""What :func:`~vsmlab.analysis.stiffness_range` returns: the extremes, the range and each pose's class."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..._constants import POINT_CLASSES  # its one definition, dependency-free (io writes the class names too)

#: Default tolerance of the certificate: the gap in ``ln det K_x`` at which a pose stops (both paths; here, in
#: a module without compiled kernels, so that the exact path reads it without importing them).
DEFAULT_TOLERANCE = 1e-6

__all__ = ["StiffnessExtreme", "StiffnessRange", "BranchAndBoundResult", "point_classes", "POINT_CLASSES"]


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


@dataclass(frozen=True)
class BranchAndBoundResult:
    """The certified extreme at every pose of a batch: of the search driver's branch and bound
    (:func:`._driver.branch_and_bound`), or of a closed form (``_faces.ends_maximum``, ``cone_minimum``).

    Attributes
    ----------
    value : ndarray, shape (N,)
        The best ``ln det K_x`` found (the incumbent); NaN where no feasible point was found, ``-inf`` for
        a minimum that is unbounded below (see the module docstring) or a maximum with no positive definite
        ``K_x``.
    u : ndarray, shape (N, d)
        Its preload coordinates (NaN where infeasible); for a minimum that is unbounded below, a feasible
        point where ``K_x`` is not positive definite.
    bound : ndarray, shape (N,)
        An upper bound of the true maximum, or a lower bound of the true minimum.
    gap : ndarray, shape (N,)
        ``|bound - value|`` (0 where both are ``-inf``); the true extreme lies within it.
    feasible : ndarray of bool, shape (N,)
        A feasible point was found.
    certified : ndarray of bool, shape (N,)
        The search finished within its budget: the gap is at most the tolerance, or the pose is proved
        infeasible.
    boxes : int
        Boxes evaluated over the whole batch.
    """

    value: np.ndarray
    u: np.ndarray
    bound: np.ndarray
    gap: np.ndarray
    feasible: np.ndarray
    certified: np.ndarray
    boxes: int
