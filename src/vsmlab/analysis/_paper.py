"""The paper's Table 1 and design conclusions, compared with computed tables.

Public names
------------
paper_table1            the paper's Table 1 as printed (package data ``vsmlab/data/table1_paper.json``)
compare_tables          cell-by-cell differences of computed tables to the paper's
summarise_differences   how many cells of one source agree with the paper, and how far the others are
check_conclusions       the paper's design conclusions (its Section 4) evaluated on any set of tables
paper_preload_net_force the end-effector force the ``paper`` preload leaves unbalanced
via_count, via_variation  number of VIAs of a design; the stiffness variation one VIA adds
Conclusion, Difference, DifferenceSummary, NetForce  the results

Nothing here is typed in by hand: every number and every "holds" / "does not hold" is computed from the
tables it is given.  This module only computes: no files are written and Matplotlib is not used.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from importlib import resources

import numpy as np

from ..errors import FileFormatError
from ..model import DESIGN_IDS, DESIGNS, PAPER_GEOMETRIES, design, paper_spring
from ._metrics import StiffnessTable, TableRow, wssm
from ._workspace import DEFAULT_RESOLUTION

__all__ = ["Conclusion", "Difference", "DifferenceSummary", "NetForce", "paper_table1", "compare_tables",
           "summarise_differences", "check_conclusions", "paper_preload_net_force", "via_count", "via_variation",
           "DIFF_THRESHOLD", "PAPER_SOURCE", "OURS_CONSISTENT", "OURS_PAPER", "PAPER_PROVENANCE", "VIA_DESIGNS",
           "VIA_SPREAD_TOL", "VIA_LAW_TOL", "TWICE_TOL", "SAME_AREA_RTOL"]

#: A cell of ours is marked as different from the paper when ``|ours - paper|`` exceeds this.
DIFF_THRESHOLD = 0.05
#: Labels of the three sources of a Table 1.
PAPER_SOURCE = "paper (as printed)"
OURS_CONSISTENT = "ours, consistent preload"
OURS_PAPER = "ours, paper preload ker(J)"
#: The designs whose only stiffness freedom is the co-contraction of their VIAs.
VIA_DESIGNS = ("R^2RR+R^RR", "2R^2RR")
#: Tolerances of the conclusion checks (stated in the report next to each check).
VIA_SPREAD_TOL = 0.01
VIA_LAW_TOL = 0.006  # the paper's two-decimal rounding is worth up to 0.005
TWICE_TOL = 0.01
SAME_AREA_RTOL = 0.05
_PAPER_DATA = "table1_paper.json"
#: Where the paper's numbers come from (printed in the report).
PAPER_PROVENANCE = ("the paper's Table 1 as printed (two decimals), transcribed from the paper; package data "
                    f"vsmlab/data/{_PAPER_DATA}")


# --------------------------------------------------------------------------------------------------
# results
# --------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Conclusion:
    """One design conclusion of the paper, checked on one table source.

    Parameters
    ----------
    key : str
        Short identifier, e.g. ``"redundancy-two"``.
    claim : str
        The paper's statement, in our words.
    comparison : str
        The comparison that decides it (statistic, tolerance).
    source : str
        Which numbers: :data:`PAPER_SOURCE`, :data:`OURS_CONSISTENT` or :data:`OURS_PAPER` (or any label).
    geometry : str
        Geometry name (``"A"``, ``"B"``) or ``"A, B"`` for a check across geometries.
    holds : bool or None
        None when the numbers needed are missing (e.g. the paper prints no workspace areas).
    numbers : str
        The numbers behind the verdict.

    See Also
    --------
    check_conclusions : makes them.
    """

    key: str
    claim: str
    comparison: str
    source: str
    geometry: str
    holds: bool | None
    numbers: str

    @property
    def verdict(self) -> str:
        """``"holds"``, ``"does not hold"`` or ``"not checkable"`` (``holds`` True, False, None)."""
        return {True: "holds", False: "does not hold", None: "not checkable"}[self.holds]


@dataclass(frozen=True)
class Difference:
    """One cell of ours against the paper's printed value (two decimals).

    Parameters
    ----------
    geometry : str
        ``"A"`` or ``"B"``, a key of :data:`~vsmlab.model.PAPER_GEOMETRIES`.
    source : str
        Label of our numbers, e.g. :data:`OURS_CONSISTENT`.
    design : str
        Design id, e.g. ``"3R^RR"``.
    solution : tuple of int, shape (n_legs,)
        Kinematic solution of the cell.
    paper : float
        The paper's printed ``wssm``.
    ours : float or None
        Our ``wssm``; None when our workspace is empty.

    See Also
    --------
    compare_tables : makes them.
    """

    geometry: str
    source: str
    design: str
    solution: tuple
    paper: float
    ours: float | None

    @property
    def delta(self) -> float:
        """``ours - paper`` (NaN when our cell is empty)."""
        return float("nan") if self.ours is None else float(self.ours - self.paper)

    @property
    def marked(self) -> bool:
        """Whether ``|ours - paper| > DIFF_THRESHOLD`` (an empty cell of ours is marked too)."""
        return not (abs(self.delta) <= DIFF_THRESHOLD)


@dataclass(frozen=True)
class DifferenceSummary:
    """How the cells of one source compare with the paper, over all cells and without the VIA designs.

    Parameters
    ----------
    source : str
        Label of our numbers.
    cells : int
        Cells compared.
    within : int
        Cells with ``|ours - paper| <= DIFF_THRESHOLD``.
    max_abs, mean_abs : float
        Largest and mean ``|ours - paper|`` (empty cells ignored; NaN if there is none).
    cells_no_via, within_no_via : int
        The same counts over the designs without a VIA.
    mean_abs_no_via : float
        Mean ``|ours - paper|`` over the designs without a VIA.

    See Also
    --------
    summarise_differences : makes them.
    """

    source: str
    cells: int
    within: int
    max_abs: float
    mean_abs: float
    cells_no_via: int
    within_no_via: int
    mean_abs_no_via: float


@dataclass(frozen=True)
class NetForce:
    """The end-effector force that the ``paper`` preload leaves at the maximum-stiffness solution, over a
    workspace.

    Parameters
    ----------
    design, geometry : str
        Design id and geometry name.
    solution : tuple of int, shape (n_legs,)
        Kinematic solution.
    mean, median, max : float
        Mean, median and maximum of ``|A^T tau - f|`` over the feasible workspace points (NaN if there are
        none).
    points : int
        Feasible workspace points.

    See Also
    --------
    paper_preload_net_force : makes them.
    """

    design: str
    geometry: str
    solution: tuple
    mean: float
    median: float
    max: float
    points: int


# --------------------------------------------------------------------------------------------------
# the paper's Table 1
# --------------------------------------------------------------------------------------------------
def paper_table1() -> dict:
    """The paper's Table 1 as printed (two decimals), one table per geometry.

    The numbers are package data (``vsmlab/data/table1_paper.json``), transcribed from the paper; the paper
    prints no workspace sizes, so every row has ``points = 0`` and ``area = nan``.

    Returns
    -------
    dict of str to StiffnessTable
        ``{"A": ..., "B": ...}`` with ``preload_space = "as printed"`` and ``resolution = 0`` (unknown); each
        table has 40 rows (every design and kinematic solution).

    Raises
    ------
    FileFormatError
        If the package data file is missing or malformed.

    See Also
    --------
    compare_tables, check_conclusions : use it.
    vsmlab.analysis.stiffness_table : computes the same table.
    """
    try:
        text = resources.files("vsmlab").joinpath("data", _PAPER_DATA).read_text(encoding="utf-8")
        data = json.loads(text)
        out = {}
        for g in data["geometries"]:
            rows = tuple(TableRow(str(r["design"]), tuple(int(s) for s in r["solution"]), float(r["wssm"]), 0,
                                  float("nan")) for r in g["rows"])
            out[str(g["name"])] = StiffnessTable((float(g["r"]), float(g["l"]), float(g["e"])), 0, "as printed",
                                                 rows, 0.0)
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise FileFormatError(f"the packaged paper table vsmlab/data/{_PAPER_DATA} is unreadable: {exc}") from None
    return out


# --------------------------------------------------------------------------------------------------
# comparison with the paper
# --------------------------------------------------------------------------------------------------
def compare_tables(ours: dict, paper: dict, *, source: str = OURS_CONSISTENT) -> tuple:
    """Cell-by-cell differences between our tables and the paper's.

    Parameters
    ----------
    ours, paper : dict of str to StiffnessTable
        Keyed by geometry name; only geometries and cells present in both are compared.
    source : str, optional
        Label of ``ours`` in the result.

    Returns
    -------
    tuple of Difference
        One per compared cell, ordered by decreasing ``|ours - paper|`` (empty cells of ours first).

    See Also
    --------
    summarise_differences : counts them.
    paper_table1 : the paper's tables.
    """
    out = []
    for g, ptab in paper.items():
        if g not in ours:
            continue
        for prow in ptab.rows:
            try:
                orow = ours[g].cell(prow.design, prow.solution)
            except KeyError:
                continue
            out.append(Difference(g, source, prow.design, prow.solution, float(prow.wssm), orow.wssm))
    return tuple(sorted(out, key=lambda d: -abs(d.delta) if math.isfinite(d.delta) else -math.inf))


def summarise_differences(differences, source: str) -> DifferenceSummary:
    """Counts and sizes of the differences of one source to the paper.

    Parameters
    ----------
    differences : iterable of Difference
        E.g. from :func:`compare_tables`; only those with ``source`` are counted.
    source : str
        The source to summarise.

    Returns
    -------
    DifferenceSummary
        Over all cells of ``source`` and over those of the designs without a VIA (:func:`via_count` 0); the
        sizes are NaN when there is no non-empty cell.

    Raises
    ------
    KeyError
        If a difference names a design that is not one of the paper's.

    See Also
    --------
    compare_tables : makes the differences.
    """
    ds = [d for d in differences if d.source == source]
    ad = np.array([abs(d.delta) for d in ds], dtype=float)
    nv = np.array([abs(d.delta) for d in ds if via_count(d.design) == 0], dtype=float)
    return DifferenceSummary(source, len(ds), int(np.sum(ad <= DIFF_THRESHOLD)), _stat(np.max, ad),
                             _stat(np.mean, ad), len(nv), int(np.sum(nv <= DIFF_THRESHOLD)), _stat(np.mean, nv))


def _stat(fn, values) -> float:
    """``fn`` over the finite values, NaN when there is none."""
    finite = values[np.isfinite(values)]
    return float(fn(finite)) if finite.size else float("nan")


# --------------------------------------------------------------------------------------------------
# the paper's design conclusions
# --------------------------------------------------------------------------------------------------
def _values(table: StiffnessTable, design_id: str) -> list:
    return [r.wssm for r in table.rows if r.design == design_id and r.wssm is not None]


def _areas(table: StiffnessTable, design_id: str) -> list:
    return [r.area for r in table.rows if r.design == design_id and r.wssm is not None and math.isfinite(r.area)]


def _mean(v):
    return float(np.mean(v)) if len(v) else float("nan")


def _summ(table, d, what="wssm") -> str:
    v = _values(table, d) if what == "wssm" else _areas(table, d)
    if not v:
        return f"{d}: no values"
    return f"{d}: mean {_mean(v):.3f} (range {min(v):.3f} to {max(v):.3f})"


def via_count(design_id: str) -> int:
    """Number of VIA joints of one of the paper's designs.

    Parameters
    ----------
    design_id : str
        One of :data:`vsmlab.model.DESIGN_IDS`.

    Returns
    -------
    int
        1 for ``R^2RR+R^RR``, 2 for ``2R^2RR``, 0 for the others.

    Raises
    ------
    KeyError
        For an unknown design id.

    See Also
    --------
    via_variation : what one VIA adds to ``wssm``.
    """
    return sum(kind == "via" for leg in DESIGNS[design_id].legs for kind in leg)


def via_variation(spring=None) -> float:
    """``ln(s'(gamma_max) / s'(0))``: the stiffness variation one VIA adds (SPEC section 9, erratum 1).

    Parameters
    ----------
    spring : SpringLaw, optional
        Default :func:`vsmlab.model.paper_spring`.

    Returns
    -------
    float
        About 1.5946 for the paper's spring law.

    See Also
    --------
    via_count : how many VIAs a design has.
    check_conclusions : the ``via-spring-law`` check uses it.
    """
    s = spring or paper_spring()
    return float(math.log(float(s.stiffness(s.gamma_max)) / float(s.stiffness(0.0))))


def _compare_means(key, claim, source, g, table, a, others, larger: bool) -> Conclusion:
    ma = _mean(_values(table, a))
    parts, ok = [_summ(table, a)], []
    for b in others:
        mb = _mean(_values(table, b))
        parts.append(_summ(table, b))
        ok.append(None if not (math.isfinite(ma) and math.isfinite(mb)) else (ma > mb if larger else ma < mb))
    holds = None if None in ok else all(ok)
    return Conclusion(key, claim, "mean over the kinematic solutions of wssm", source, g, holds, "; ".join(parts))


def check_conclusions(tables: dict, *, source: str = OURS_CONSISTENT, spring=None) -> tuple:
    """Evaluate the paper's design conclusions (its Section 4) on a set of tables.

    Parameters
    ----------
    tables : dict of str to StiffnessTable
        One table per geometry (keys are geometry names, e.g. ``"A"``, ``"B"``), each with the six designs.
    source : str, optional
        Label of the tables in the result.
    spring : SpringLaw, optional
        The spring law the VIA value is derived from (default the paper's).

    Returns
    -------
    tuple of Conclusion
        The cross-geometry check first, then each per-geometry check for every geometry: ``1 + 7 * len(tables)``
        conclusions.

    See Also
    --------
    paper_table1 : the paper's tables, on which the area checks are not checkable.
    vsmlab.analysis.stiffness_table : computes tables.

    Notes
    -----
    The checks, each stated in its ``comparison`` field:

    ``via-independent``
        The VIA designs' cells (``R^2RR+R^RR``, ``2R^2RR``) spread by at most 0.01 over every solution and
        geometry.
    ``via-spring-law``
        Every VIA cell is within 0.006 of ``k ln(s'(gamma_max)/s'(0))``, ``k`` the number of VIAs.
    ``via-twice``
        Mean of ``2R^2RR`` over mean of ``R^2RR+R^RR`` is ``2 +- 0.01``.
    ``redundancy-two``
        Mean ``wssm`` of ``2R^2RR`` exceeds those of ``2R^R^R`` and ``4R^RR``.
    ``redundancy-one``
        Mean ``wssm`` of ``R^2RR+R^RR`` is below those of ``R^R^R+R^RR`` and ``3R^RR``.
    ``activated-varies-more``
        Mean ``wssm`` of ``R^R^R+R^RR`` exceeds that of ``R^2RR+R^RR``.
    ``activated-same-workspace``
        Mean workspace areas of ``R^R^R+R^RR`` and ``R^2RR+R^RR`` within 5 %.
    ``4RRR-confined``
        Mean workspace area of ``4R^RR`` below those of ``2R^2RR`` and ``2R^R^R``.
    """
    via = list(VIA_DESIGNS)
    names = list(tables)
    out = []
    # across geometries
    lines, spreads = [], []
    for d in via:
        v = [x for g in names for x in _values(tables[g], d)]
        if v:
            spreads.append(max(v) - min(v))
            lines.append(f"{d}: {min(v):.3f} to {max(v):.3f} (spread {max(v) - min(v):.3f})")
    out.append(Conclusion(
        "via-independent", "The VIA designs (R^2RR+R^RR, 2R^2RR) are independent of geometry and kinematic solution",
        f"spread (max - min) of wssm over all solutions of geometries {', '.join(names)} at most {VIA_SPREAD_TOL}",
        source, ", ".join(names), (all(s <= VIA_SPREAD_TOL for s in spreads) if len(spreads) == len(via) else None),
        "; ".join(lines) or "no values"))
    unit = via_variation(spring)
    for g in names:
        t = tables[g]
        errs, parts = [], []
        for d in via:
            k = via_count(d)
            v = _values(t, d)
            if v:
                err = max(abs(x - k * unit) for x in v)
                errs.append(err)
                parts.append(f"{d}: expected {k} x {unit:.4f} = {k * unit:.4f}, largest deviation {err:.4f}")
        out.append(Conclusion(
            "via-spring-law", "The VIA designs' value is set by the spring law alone",
            f"every VIA cell within {VIA_LAW_TOL} of k ln(s'(gamma_max)/s'(0)), k = number of VIAs",
            source, g, (all(e <= VIA_LAW_TOL for e in errs) if len(errs) == len(via) else None), "; ".join(parts)))
        m1, m2 = _mean(_values(t, "R^2RR+R^RR")), _mean(_values(t, "2R^2RR"))
        ratio = m2 / m1 if (math.isfinite(m1) and m1 != 0) else float("nan")
        out.append(Conclusion(
            "via-twice", "2R^2RR has twice the value of R^2RR+R^RR",
            f"ratio of the means over kinematic solutions within 2 +- {TWICE_TOL}", source, g,
            None if not math.isfinite(ratio) else abs(ratio - 2.0) <= TWICE_TOL,
            f"2R^2RR mean {m2:.3f} / R^2RR+R^RR mean {m1:.3f} = {ratio:.4f}"))
        out.append(_compare_means(
            "redundancy-two", "With redundancy of order two, actuators in the base vary stiffness more: "
            "2R^2RR varies more than 2R^R^R and 4R^RR", source, g, t, "2R^2RR", ("2R^R^R", "4R^RR"), True))
        out.append(_compare_means(
            "redundancy-one", "With simple redundancy, R^2RR+R^RR varies less than R^R^R+R^RR and 3R^RR",
            source, g, t, "R^2RR+R^RR", ("R^R^R+R^RR", "3R^RR"), False))
        out.append(_compare_means(
            "activated-varies-more", "R^R^R+R^RR allows bigger stiffness variations than R^2RR+R^RR",
            source, g, t, "R^R^R+R^RR", ("R^2RR+R^RR",), True))
        a1, a2 = _mean(_areas(t, "R^R^R+R^RR")), _mean(_areas(t, "R^2RR+R^RR"))
        rel = abs(a1 - a2) / a2 if (math.isfinite(a1) and math.isfinite(a2) and a2 > 0) else float("nan")
        out.append(Conclusion(
            "activated-same-workspace", "R^R^R+R^RR keeps the workspace size of R^2RR+R^RR",
            f"mean workspace areas over kinematic solutions within {SAME_AREA_RTOL:.0%} of each other",
            source, g, None if not math.isfinite(rel) else rel <= SAME_AREA_RTOL,
            "the paper prints no workspace sizes" if not math.isfinite(rel) else
            f"area {_summ(t, 'R^R^R+R^RR', 'area')}; {_summ(t, 'R^2RR+R^RR', 'area')}; "
            f"relative difference {rel:.1%}"))
        a4 = _mean(_areas(t, "4R^RR"))
        others = [_mean(_areas(t, d)) for d in ("2R^2RR", "2R^R^R")]
        known = math.isfinite(a4) and all(math.isfinite(a) for a in others)
        out.append(Conclusion(
            "4RRR-confined", "4R^RR works in a more confined workspace (than 2R^2RR and 2R^R^R)",
            "mean workspace area over kinematic solutions smaller", source, g,
            (a4 < min(others)) if known else None,
            "the paper prints no workspace sizes" if not known else
            "area " + "; ".join(_summ(t, d, "area") for d in ("4R^RR", "2R^2RR", "2R^R^R"))))
    return tuple(out)


# --------------------------------------------------------------------------------------------------
# net force of the paper's preload
# --------------------------------------------------------------------------------------------------
def paper_preload_net_force(designs=DESIGN_IDS, *, geometries=None, resolution: int = DEFAULT_RESOLUTION,
                            solution=None) -> tuple:
    """The net end-effector force ``|A^T tau|`` the ``paper`` preload leaves at maximum stiffness.

    Parameters
    ----------
    designs : sequence of str, optional
        Design ids (default all six).
    geometries : dict of str to (r, l, e), optional
        Default :data:`vsmlab.model.PAPER_GEOMETRIES`.
    resolution : int, optional
        Grid points per axis (default 201).
    solution : sequence of int, shape (n_legs,), optional
        Kinematic solution (default all 1s, for each design's number of legs).

    Returns
    -------
    tuple of NetForce
        One per geometry and design (geometry-major), from
        ``stiffness_range(..., space="paper").maximum.residual_force`` over the workspace.

    Raises
    ------
    ResolutionError
        If ``resolution`` is out of range.
    UnknownDesignError
        For an unknown design id.
    GeometryError
        For a geometry whose lengths are not positive finite numbers.

    See Also
    --------
    vsmlab.analysis.wssm, vsmlab.analysis.stiffness_range : what it evaluates.
    """
    geometries = dict(PAPER_GEOMETRIES if geometries is None else geometries)
    out = []
    for g, (r, l, e) in geometries.items():
        for d in designs:
            mech = design(d, r=r, l=l, e=e)
            sol = tuple(solution) if solution is not None else (1,) * mech.n_legs
            res = wssm(mech, sol, resolution=resolution, space="paper")
            rf = np.linalg.norm(res.range.maximum.residual_force, axis=-1)
            rf = rf[res.range.feasible & np.isfinite(rf)]
            stat = (lambda fn: float(fn(rf)) if rf.size else float("nan"))
            out.append(NetForce(d, g, sol, stat(np.mean), stat(np.median), stat(np.max), int(rf.size)))
    return tuple(out)
