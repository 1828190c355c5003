"""The reproduction report: the paper's Table 1 recomputed, compared and illustrated (issue 4).

:func:`write_report` computes Table 1 (:func:`vsmlab.metrics.stiffness_table`) for both paper geometries
(:data:`vsmlab.designs.PAPER_GEOMETRIES`) under both preload spaces (``consistent`` and ``paper``), checks the
paper's design conclusions against the computed numbers, measures the net force the ``paper`` preload leaves,
draws the figures (:mod:`vsmlab.plotting`) and writes ``report.md`` and a self-contained ``report.html``
(images embedded as base64 data URIs, inline CSS, no external links, scripts or fonts) plus the PNG files.

The building blocks are public so that a notebook can use them on its own tables:

* :func:`paper_table1` -- the paper's Table 1 as printed (package data ``vsmlab/data/table1_paper.json``);
* :func:`compare_tables` -- cell-by-cell differences to the paper;
* :func:`check_conclusions` -- the paper's design conclusions evaluated on any set of tables;
* :func:`paper_preload_net_force` -- the end-effector force the ``paper`` preload leaves unbalanced.

Nothing in the report is typed in by hand: every number and every "holds" / "does not hold" is computed from
the tables at the time the report is written.
"""

from __future__ import annotations

import base64
import datetime as _dt
import html
import json
import math
import os
import platform
import re
import sys
import time
from dataclasses import dataclass, field
from importlib import metadata, resources
from pathlib import Path

import numpy as np

from ..model._designs import DESIGN_IDS, DESIGNS, PAPER_GEOMETRIES, design
from ..errors import FileFormatError, OptionError
from ..analysis._kinematics import CONDITION_CUTOFF
from ..model._mechanism import solutions
from ..analysis._metrics import StiffnessTable, TableRow, stiffness_table, wssm
from ..model._springs import paper_spring
from ..analysis._workspace import DEFAULT_RESOLUTION, check_resolution

__all__ = ["ReportResult", "Conclusion", "Difference", "NetForce", "write_report", "prepare_output_dir",
           "paper_table1", "compare_tables", "check_conclusions", "paper_preload_net_force", "DIFF_THRESHOLD",
           "PAPER_SOURCE", "OURS_CONSISTENT", "OURS_PAPER", "PAPER_PROVENANCE", "SV_MAP_GEOMETRY"]

#: A cell of ours is marked as different from the paper when ``|ours - paper|`` exceeds this.
DIFF_THRESHOLD = 0.05
#: Labels of the three sources of a Table 1.
PAPER_SOURCE = "paper (as printed)"
OURS_CONSISTENT = "ours, consistent preload"
OURS_PAPER = "ours, paper preload ker(J)"
#: Tolerances of the conclusion checks (stated in the report next to each check).
VIA_SPREAD_TOL = 0.01
VIA_LAW_TOL = 0.006  # the paper's two-decimal rounding is worth up to 0.005
TWICE_TOL = 0.01
SAME_AREA_RTOL = 0.05
_N_LARGEST = 10
_PAPER_DATA = "table1_paper.json"


# --------------------------------------------------------------------------------------------------
# results
# --------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Conclusion:
    """One design conclusion of the paper, checked on one table source.

    Attributes
    ----------
    key : str
        Short identifier, e.g. ``"redundancy-two"``.
    claim : str
        The paper's statement, in our words.
    comparison : str
        The comparison that decides it (statistic, tolerance).
    source : str
        Which numbers: :data:`PAPER_SOURCE`, :data:`OURS_CONSISTENT` or :data:`OURS_PAPER`.
    geometry : str
        Geometry name (``"A"``, ``"B"``) or ``"A, B"`` for a check across geometries.
    holds : bool or None
        None when the numbers needed are missing (e.g. the paper prints no workspace areas).
    numbers : str
        The numbers behind the verdict.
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
        """``"holds"``, ``"does not hold"`` or ``"not checkable"``."""
        return {True: "holds", False: "does not hold", None: "not checkable"}[self.holds]


@dataclass(frozen=True)
class Difference:
    """One cell of ours against the paper's printed value."""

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
class NetForce:
    """The end-effector force the ``paper`` preload leaves at the maximum-stiffness solution.

    Attributes
    ----------
    design, geometry : str
    solution : tuple of int
    mean, median, max : float
        Mean, median and maximum of ``|A^T tau - f|`` over the feasible workspace points (NaN if there are
        none).
    points : int
        Feasible workspace points.
    """

    design: str
    geometry: str
    solution: tuple
    mean: float
    median: float
    max: float
    points: int


@dataclass(frozen=True)
class ReportResult:
    """What :func:`write_report` wrote and computed.

    Attributes
    ----------
    out_dir, markdown, html : Path
        The output folder and the two report files.
    figures : tuple of Path
        The PNG files.
    timings : tuple of (str, float)
        Wall time in seconds of each step, in order.
    total_seconds : float
    resolution : int
    tables : dict
        ``tables[space][geometry]`` -> :class:`~vsmlab.metrics.StiffnessTable`, space in
        ``("consistent", "paper")``, geometry in ``("A", "B")``.
    paper : dict
        ``paper[geometry]`` -> the paper's Table 1 (:func:`paper_table1`).
    differences : tuple of Difference
    conclusions : tuple of Conclusion
    net_forces : tuple of NetForce
    """

    out_dir: Path
    markdown: Path
    html: Path
    figures: tuple
    timings: tuple
    total_seconds: float
    resolution: int
    tables: dict = field(repr=False)
    paper: dict = field(repr=False)
    differences: tuple = field(repr=False)
    conclusions: tuple = field(repr=False)
    net_forces: tuple = field(repr=False)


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
        ``{"A": ..., "B": ...}`` with ``preload_space = "as printed"`` and ``resolution = 0`` (unknown).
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


#: Where the paper's numbers come from (printed in the report).
PAPER_PROVENANCE = ("the paper's Table 1 as printed (two decimals), transcribed from the paper; package data "
                    f"vsmlab/data/{_PAPER_DATA}")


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
        Ordered by decreasing ``|ours - paper|`` (empty cells of ours first).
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


def _via_count(design_id: str) -> int:
    return sum(kind == "via" for leg in DESIGNS[design_id].legs for kind in leg)


def _via_value(spring=None) -> float:
    """``ln(s'(gamma_max) / s'(0))``: the stiffness variation one VIA adds (SPEC section 9, erratum 1)."""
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
        The cross-geometry check first, then each per-geometry check for every geometry.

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
    via = [d for d in ("R^2RR+R^RR", "2R^2RR")]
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
    unit = _via_value(spring)
    for g in names:
        t = tables[g]
        errs, parts = [], []
        for d in via:
            k = _via_count(d)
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
    geometries : dict of str to (r, l, e), optional
        Default :data:`vsmlab.designs.PAPER_GEOMETRIES`.
    resolution : int, optional
    solution : sequence of int, optional
        Kinematic solution (default all 1s, for each design's number of legs).

    Returns
    -------
    tuple of NetForce
        One per geometry and design, from
        ``stiffness_range(..., space="paper").maximum.residual_force`` over the workspace.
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


# --------------------------------------------------------------------------------------------------
# formatting helpers
# --------------------------------------------------------------------------------------------------
def _pretty(design_id: str) -> str:
    """``"R^2RR+R^RR"`` -> ``"R̂²RR+R̂RR"`` (hat = actuated)."""
    return re.sub(r"R\^(2?)", lambda m: "R\u0302" + ("\u00b2" if m.group(1) else ""), design_id)


def _fmt(v, nd=3) -> str:
    return "empty" if v is None else f"{v:.{nd}f}"


def _columns() -> list:
    return solutions(4)


def _versions() -> list:
    out = [("vsmlab", _pkg_version("vsmlab")), ("python", platform.python_version())]
    for name in ("numpy", "scipy", "matplotlib"):
        out.append((name, _pkg_version(name)))
    out.append(("platform", f"{platform.system()} {platform.release()} {platform.machine()}, "
                            f"{os.cpu_count()} CPUs"))
    return out


def _pkg_version(name: str) -> str:
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        mod = sys.modules.get(name)
        return getattr(mod, "__version__", "unknown")


def _errata(unit: float) -> list:
    """The errata of SPEC section 9 (and the preload remark of section 5), in our words: (title, text)."""
    s = paper_spring()
    return [
        ("The spring law is a sum, not a product",
         "The paper prints the spring torque as 5 sin(gamma) * gamma^3. That function is even, so it cannot be the "
         "point-symmetric law the text describes; its stiffness is zero at gamma = 0 (ln det K_min would be "
         "-infinity) and it is not convex. We use s(gamma) = 5 sin(gamma) + gamma^3 on |gamma| <= pi, which is odd, "
         f"strictly increasing and has convex stiffness 5 cos(gamma) + 3 gamma^2, minimum {s.stiffness(0.0):g} at 0. "
         f"What it changes: with the sum, a VIA's stiffness ratio is s'(pi)/s'(0) = (3 pi^2 - 5)/5, so one VIA adds "
         f"ln((3 pi^2 - 5)/5) = {unit:.4f} and two add {2 * unit:.4f}, which are the paper's 1.59 and 3.19. "
         "The product form could not give those rows at all."),
        ("The VIA rows are exact and geometry-free",
         "For R^2RR+R^RR and 2R^2RR the only freedom is the co-contraction of each VIA, which scales that joint's "
         "stiffness by the same factor at every pose. The determinant ratio, hence sv, is the same constant at every "
         "point, for every kinematic solution and geometry. What it changes: these rows are a sharp test of an "
         "implementation (they must match to rounding), and say nothing about the geometry."),
        ("The other rows are not reproduced",
         "No reading of the paper we know of reproduces its other rows: an independent search over some 700 "
         "formulation variants (null-space Jacobians, filters, domains, grids, local against global optimisers) "
         "found none within 0.02 of every entry; the differences run from about 0.05 to 0.5. What it changes: this "
         "report shows the paper's numbers beside ours instead of claiming agreement, and checks which of the "
         "paper's design conclusions survive with our numbers. The test suite checks our consistent-model values "
         "against those of an independent implementation of the same model."),
        ("The paper's preload space is not self-equilibrated",
         "The paper takes the preload torques from ker(J) of the constraint Jacobian. In general such torques push "
         "on the end-effector (A^T N u is not zero), so the 'preload' is really an unbalanced force. We default to "
         "ker(A^T), the torques that exert no net force (consistent), and also compute the paper's reading "
         "(paper); the net force it leaves is listed below. What it changes: the two readings give different "
         "tables for every design with a preload space (all except the VIA designs, whose p = 2)."),
    ]


# --------------------------------------------------------------------------------------------------
# the report itself
# --------------------------------------------------------------------------------------------------
class _Clock:
    def __init__(self):
        self.steps = []

    def step(self, name):
        clock = self

        class _Step:
            def __enter__(self):
                self.t0 = time.perf_counter()

            def __exit__(self, *exc):
                clock.steps.append((name, time.perf_counter() - self.t0))
                return False
        return _Step()


def prepare_output_dir(out_dir) -> Path:
    """Create the output folder if missing and check that it is a writable folder.

    Parameters
    ----------
    out_dir : str or Path

    Returns
    -------
    Path

    Raises
    ------
    OptionError
        If it exists and is not a folder, cannot be created, or is not writable.
    """
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise OptionError(f"output {str(out)!r} exists and is not a folder; give a folder for the report")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OptionError(f"cannot create output folder {str(out)!r}: {exc.strerror}") from None
    if not os.access(out, os.W_OK | os.X_OK):
        raise OptionError(f"output folder {str(out)!r} is not writable")
    return out


def write_report(out_dir="out", *, resolution: int = DEFAULT_RESOLUTION, progress: bool = False) -> ReportResult:
    """Compute everything, draw the figures and write ``report.md`` and ``report.html`` into ``out_dir``.

    Parameters
    ----------
    out_dir : str or Path, optional
        Output folder (created if missing, default ``out``).
    resolution : int, optional
        Grid points per axis of every workspace (default 201, as the paper's tables).
    progress : bool, optional
        Progress bars on stderr over the table cells (only on a terminal).

    Returns
    -------
    ReportResult

    Raises
    ------
    OptionError
        If ``out_dir`` cannot be created or is not a folder.
    ResolutionError
        If ``resolution`` is out of range.
    """
    t_start = time.perf_counter()
    n = check_resolution(resolution)
    out = prepare_output_dir(out_dir)
    clock = _Clock()
    paper = paper_table1()
    tables = {"consistent": {}, "paper": {}}
    for space in ("consistent", "paper"):
        for g, (r, l, e) in PAPER_GEOMETRIES.items():
            with clock.step(f"Table 1, geometry {g}, {space} preload ({len(_all_cells())} cells)"):
                tables[space][g] = stiffness_table(DESIGN_IDS, r=r, l=l, e=e, resolution=n, space=space,
                                                   progress=progress)
    with clock.step("conclusions and differences"):
        conclusions = (check_conclusions(paper, source=PAPER_SOURCE)
                       + check_conclusions(tables["consistent"], source=OURS_CONSISTENT)
                       + check_conclusions(tables["paper"], source=OURS_PAPER))
        differences = (compare_tables(tables["consistent"], paper, source=OURS_CONSISTENT)
                       + compare_tables(tables["paper"], paper, source=OURS_PAPER))
    with clock.step("net force of the paper preload (solution all 1s, 12 workspaces)"):
        net = paper_preload_net_force(DESIGN_IDS, resolution=n)
    figures = _draw_figures(out, n, clock)
    ctx = dict(resolution=n, tables=tables, paper=paper, conclusions=conclusions, differences=differences,
               net=net, figures=figures, clock=clock, out=out)
    with clock.step("write report.md and report.html"):
        md_path, html_path = out / "report.md", out / "report.html"
        # the timing table inside the files lists every step up to here; the write itself is in the result
        total_so_far = time.perf_counter() - t_start
        ctx["total"] = total_so_far
        md_text = _markdown(ctx)
        html_text = _html(ctx)
        from ..io._atomic import atomic_write
        with atomic_write(md_path) as fh:
            fh.write(md_text)
        with atomic_write(html_path) as fh:
            fh.write(html_text)
        for path in [md_path, html_path] + [f["path"] for f in figures]:
            _make_readable(path)
    return ReportResult(out, md_path, html_path, tuple(f["path"] for f in figures), tuple(clock.steps),
                        time.perf_counter() - t_start, n, tables, paper, differences, conclusions, net)


def _make_readable(path: Path):
    """Give an output file the permissions of a normally created file (temporary files are 0600)."""
    umask = os.umask(0)
    os.umask(umask)
    try:
        os.chmod(path, 0o666 & ~umask)
    except OSError:
        pass


def _all_cells() -> list:
    return [(d, s) for d in DESIGN_IDS for s in solutions(DESIGNS[d].n_legs)]


# --------------------------------------------------------------------------------------------------
# figures
# --------------------------------------------------------------------------------------------------
SV_MAP_GEOMETRY = "A"


def _draw_figures(out: Path, n: int, clock: _Clock) -> list:
    """Draw and save the figures; returns dicts with path, title, caption."""
    from matplotlib.figure import Figure

    from ..viz import _plotting as plotting

    figs = []

    def save(fig, name, title, caption):
        path = out / name
        plotting.save_figure(fig, path)
        figs.append({"path": path, "title": title, "caption": caption})

    rB, lB, eB = PAPER_GEOMETRIES["B"]
    with clock.step("Figure 4 (4R^RR, geometry B, solution 1111)"):
        save(plotting.figure4(r=rB, l=lB, e=eB, solution=(1, 1, 1, 1), resolution=n), "figure4.png",
             "Figure 4: minimised and maximised ln det K_x of 4R^RR",
             f"4R^RR, r = {rB:g}, l = {lB:g}, e = {eB:g} (geometry B), kinematic solution [1, 1, 1, 1], N = {n}, "
             "consistent preload: minimised (left) and maximised (right) ln det K_x on one colour scale, "
             "as the paper's Figure 4.")
    rA, lA, eA = PAPER_GEOMETRIES["A"]
    with clock.step("design overview and base geometry"):
        save(plotting.design_overview(rA, lA, eA), "design_overview.png", "The six designs (the paper's Figure 1)",
             f"All six designs drawn at geometry A (r = {rA:g}, l = {lA:g}, e = {eA:g}); single arrow: SEA, "
             "double arrow: VIA.")
        save(plotting.base_geometry_figure(eA), "base_geometry.png", "Base geometry (the paper's Figure 3)",
             f"Bases on the circle of radius e = {eA:g} about the workspace origin, for 2, 3 and 4 legs, with the "
             "parameters r, l and e.")
    rS, lS, eS = PAPER_GEOMETRIES[SV_MAP_GEOMETRY]
    with clock.step(f"sv maps of the six designs (geometry {SV_MAP_GEOMETRY}, solution all 1s)"):
        maps = []
        for d in DESIGN_IDS:
            mech = design(d, r=rS, l=lS, e=eS)
            ws, values, label, _ = plotting.map_quantity(mech, (1,) * mech.n_legs, "sv", resolution=n,
                                                         space="consistent")
            maps.append((d, ws, values, label))
        finite = np.concatenate([np.asarray(v, dtype=float)[np.isfinite(v)] for _, _, v, _ in maps] or [[0.0]])
        vmin, vmax = (float(np.min(finite)), float(np.max(finite))) if finite.size else (0.0, 1.0)
        fig = Figure(figsize=(15, 9.6), layout="constrained")
        axes = fig.subplots(2, 3)
        for ax, (d, ws, values, label) in zip(axes.ravel(), maps):
            wssm_txt = f"{float(np.mean(values[np.isfinite(values)])):.3f}" if np.any(np.isfinite(values)) else "-"
            plotting.plot_map(ws, values, label=label, ax=ax, vmin=vmin, vmax=vmax, colorbar=False,
                              legend=ax is axes[0, 0],
                              title=f"{d}, solution {'1' * len(ws.solution)}: mean sv {wssm_txt}")
        fig.colorbar(axes[0, 0].images[0], ax=list(axes.ravel()), label=maps[0][3] + " (one scale for all six)",
                     shrink=0.9)
        fig.suptitle(f"sv over the workspace, geometry {SV_MAP_GEOMETRY}: r={rS:g}, l={lS:g}, e={eS:g}, "
                     f"solution all 1s, consistent preload, N={n}")
        save(fig, f"sv_maps_{SV_MAP_GEOMETRY}.png", "Stiffness variation sv of every design",
             f"sv = ln det K_max - ln det K_min over the workspace of each design, geometry {SV_MAP_GEOMETRY} "
             f"(r = {rS:g}, l = {lS:g}, e = {eS:g}), kinematic solution all 1s, consistent preload, N = {n}, "
             f"one colour scale for all six ({vmin:.2f} to {vmax:.2f}).")
    return figs


# --------------------------------------------------------------------------------------------------
# Markdown and HTML
# --------------------------------------------------------------------------------------------------
def _table_rows(ctx, g):
    """Rows of the side-by-side table of geometry g: (design, source, cells, mean) with cells a list of
    (text, marked, title) over the 16 columns."""
    paper, tables = ctx["paper"], ctx["tables"]
    cols = _columns()
    rows = []
    for d in DESIGN_IDS:
        nl = DESIGNS[d].n_legs
        for source, tab, nd in ((PAPER_SOURCE, paper.get(g), 2), (OURS_CONSISTENT, tables["consistent"][g], 3),
                                (OURS_PAPER, tables["paper"][g], 3)):
            cells = []
            vals = []
            for i, col in enumerate(cols):
                if i >= 2 ** nl or tab is None:
                    cells.append(("-", False, ""))
                    continue
                sol = col[:nl]
                try:
                    row = tab.cell(d, sol)
                except KeyError:
                    cells.append(("-", False, ""))
                    continue
                if row.wssm is not None:
                    vals.append(row.wssm)
                marked, title = False, ""
                if source != PAPER_SOURCE and paper.get(g) is not None:
                    try:
                        p = paper[g].cell(d, sol).wssm
                        delta = float("nan") if row.wssm is None else row.wssm - p
                        marked = not (abs(delta) <= DIFF_THRESHOLD)
                        title = f"ours - paper = {delta:+.3f}"
                    except KeyError:
                        pass
                cells.append((_fmt(row.wssm, nd), marked, title))
            rows.append((d, source, cells, _fmt(_mean(vals) if vals else None, nd)))
    return rows


def _area_rows(ctx, g):
    tab = ctx["tables"]["consistent"][g]
    out = []
    for d in DESIGN_IDS:
        rows = [r for r in tab.rows if r.design == d]
        out.append((d, [f"{r.points} / {r.area:.4f}" for r in rows]))
    return out


def _diff_stats(ctx):
    """Per source: cells, within threshold, max |delta|, mean |delta|, same over the non-VIA rows."""
    out = []
    for source in (OURS_CONSISTENT, OURS_PAPER):
        ds = [d for d in ctx["differences"] if d.source == source]
        ad = np.array([abs(d.delta) for d in ds], dtype=float)
        nv = np.array([abs(d.delta) for d in ds if _via_count(d.design) == 0], dtype=float)
        out.append((source, len(ds), int(np.sum(ad <= DIFF_THRESHOLD)), float(np.nanmax(ad)), float(np.nanmean(ad)),
                    len(nv), int(np.sum(nv <= DIFF_THRESHOLD)), float(np.nanmean(nv))))
    return out


def _largest(ctx, source):
    return [d for d in ctx["differences"] if d.source == source][:_N_LARGEST]


def _settings(ctx):
    s = paper_spring()
    return [
        ("grid", f"N = {ctx['resolution']} points per axis over [-(e+r+l), e+r+l]^2 (numpy.linspace, both ends)"),
        ("condition cut-off", f"points with 1/cond(A^T A) < {CONDITION_CUTOFF:g} discarded"),
        ("spring law", f"{s.describe()}: s(gamma) = 5 sin(gamma) + gamma^3, |gamma| <= pi, s(pi) = {s.torque_max:.4f}"),
        ("geometries", "; ".join(f"{g}: r = {r:g}, l = {l:g}, e = {e:g}" for g, (r, l, e) in PAPER_GEOMETRIES.items())),
        ("load", "none (f = 0); no geometric stiffness term, as in the paper"),
        ("preload spaces", "consistent: ker(A^T) (default); paper: ker(J) of the constraint Jacobian"),
        ("difference mark", f"|ours - paper| > {DIFF_THRESHOLD}"),
        ("paper's numbers", PAPER_PROVENANCE),
    ]


def _timing_rows(ctx):
    steps = list(ctx["clock"].steps)
    total = ctx["total"]
    tables = sum(t for name, t in steps if name.startswith("Table 1"))
    return steps, total, tables


def _conclusion_groups(ctx):
    """Conclusions grouped by (key, geometry): list of (claim, comparison, geometry, [(source, c)])."""
    groups, order = {}, []
    for c in ctx["conclusions"]:
        if c.key not in order:
            order.append(c.key)
        groups.setdefault((c.key, c.geometry), []).append(c)
    keys = sorted(groups, key=lambda kg: order.index(kg[0]))  # stable: geometries keep their order
    return [(groups[k][0].claim, groups[k][0].comparison, groups[k][0].geometry, groups[k]) for k in keys]


def _summary_lines(ctx):
    lines = []
    for source, n, ok, mx, mean, nnv, oknv, meannv in _diff_stats(ctx):
        lines.append(f"{source}: {ok} of {n} cells within {DIFF_THRESHOLD} of the paper (largest |difference| "
                     f"{mx:.3f}, mean {mean:.3f}); without the VIA rows {oknv} of {nnv} (mean {meannv:.3f}).")
    for source in (PAPER_SOURCE, OURS_CONSISTENT, OURS_PAPER):
        cs = [c for c in ctx["conclusions"] if c.source == source]
        h = sum(c.holds is True for c in cs)
        nh = sum(c.holds is False for c in cs)
        nc = sum(c.holds is None for c in cs)
        lines.append(f"Design conclusions with {source}: {h} hold, {nh} do not hold, {nc} not checkable "
                     f"(of {len(cs)}).")
    return lines


def _md_escape(text: str) -> str:
    return str(text).replace("|", "\\|").replace("*", "\\*").replace("_", "\\_")


def _markdown(ctx) -> str:
    n = ctx["resolution"]
    L = ["# vsmlab reproduction report",
         "",
         "Stoeffler, Kumar, Müller: *A Comparative Study on 2-DOF Variable Stiffness Mechanisms*, recomputed with "
         f"vsmlab {_pkg_version('vsmlab')} on {_dt.datetime.now().strftime('%Y-%m-%d %H:%M')} "
         f"(`vsmlab reproduce --resolution {n}`). Every number below is computed when the report is written.",
         "", "## Summary", ""]
    L += [f"- {_md_escape(s)}" for s in _summary_lines(ctx)]
    L += ["", "## Table 1: wssm, the paper's and ours", "",
          f"Columns are kinematic solutions, leg 1 first and varying fastest (an n-leg design uses the first 2^n "
          f"columns and the first n digits). Ours at N = {n}. **Bold**: |ours - paper| > {DIFF_THRESHOLD}. "
          "\"mean\" is over the design's solutions.", ""]
    cols = ["".join(map(str, c)) for c in _columns()]
    for g, (r, l, e) in PAPER_GEOMETRIES.items():
        L += [f"### Geometry {g}: r = {r:g}, l = {l:g}, e = {e:g}", "",
              "| design | numbers | " + " | ".join(cols) + " | mean |",
              "|---|---|" + "---|" * len(cols) + "---|"]
        for d, source, cells, mean in _table_rows(ctx, g):
            txt = [f"**{t}**" if m else t for t, m, _ in cells]
            L.append(f"| {_md_escape(d)} | {source} | " + " | ".join(txt) + f" | {mean} |")
        L += ["", f"Workspace size (ours; points / area at N = {n}; the same for both preload spaces):", "",
              "| design | " + " | ".join(cols[:4]) + " | ... |", "|---|" + "---|" * 5]
        for d, cells in _area_rows(ctx, g):
            L.append(f"| {_md_escape(d)} | " + " | ".join(cells[:4]) + (" | ... |" if len(cells) > 4 else " | |"))
        L.append("")
    L += ["### Largest differences", ""]
    for source in (OURS_CONSISTENT, OURS_PAPER):
        L += [f"{source}:", "", "| geometry | design | solution | paper | ours | ours - paper |", "|---|---|---|---|---|---|"]
        for d in _largest(ctx, source):
            L.append(f"| {d.geometry} | {_md_escape(d.design)} | {list(d.solution)} | {d.paper:.2f} | {_fmt(d.ours)} "
                     f"| {d.delta:+.3f} |")
        L.append("")
    L += ["## Errata (SPEC section 9) and what they change", ""]
    for i, (title, text) in enumerate(_errata(_via_value()), 1):
        L += [f"{i}. **{title}.** {_md_escape(text)}"]
    L += ["", "## The paper's design conclusions, checked", "",
          "Each statement of the paper's Section 4 is evaluated on the paper's printed numbers and on ours "
          "(both preload spaces).", ""]
    for claim, comparison, g, cs in _conclusion_groups(ctx):
        L += [f"**{_md_escape(claim)}** (geometry {g}; comparison: {_md_escape(comparison)})", ""]
        for c in cs:
            L.append(f"- {c.source}: **{c.verdict}** -- {_md_escape(c.numbers)}")
        L.append("")
    L += ["## Net force left by the paper's preload", "",
          "|A^T tau| at the maximum-stiffness solution with the `paper` preload space (ker(J)), over the "
          f"workspace of kinematic solution all 1s, N = {n}. Units: spring torque per unit length (the torque "
          f"capacity of one spring is s(pi) = {paper_spring().torque_max:.2f}). The consistent preload leaves "
          "exactly zero.", "",
          "| geometry | design | points | mean | median | max |", "|---|---|---|---|---|---|"]
    for f in ctx["net"]:
        L.append(f"| {f.geometry} | {_md_escape(f.design)} | {f.points} | {f.mean:.4g} | {f.median:.4g} "
                 f"| {f.max:.4g} |")
    L += ["", "## Figures", ""]
    for f in ctx["figures"]:
        L += [f"### {f['title']}", "", f"![{f['title']}]({f['path'].name})", "", _md_escape(f["caption"]), ""]
    L += ["## Settings", ""] + [f"- {k}: {_md_escape(v)}" for k, v in _settings(ctx)]
    L += ["", "## Versions", ""] + [f"- {k}: {v}" for k, v in _versions()]
    steps, total, tabs = _timing_rows(ctx)
    L += ["", "## Wall time", "", "| step | seconds |", "|---|---|"]
    L += [f"| {_md_escape(name)} | {t:.2f} |" for name, t in steps]
    L += [f"| total (before writing the files) | {total:.2f} |", "",
          f"The four tables take {tabs:.1f} s of {total:.1f} s ({tabs / total:.0%})." if total > 0 else "", ""]
    return "\n".join(L)


_CSS = """
body{font-family:system-ui,-apple-system,'Segoe UI',Helvetica,Arial,sans-serif;margin:2em auto;max-width:1250px;
color:#222;line-height:1.45;padding:0 1em}
h1{font-size:1.6em;border-bottom:2px solid #446;padding-bottom:.2em}h2{font-size:1.3em;margin-top:1.8em;
border-bottom:1px solid #aab}h3{font-size:1.1em}
table{border-collapse:collapse;margin:.6em 0 1.2em;font-size:.86em}
th,td{border:1px solid #ccd;padding:.2em .45em;text-align:right}th{background:#eef}
td.l,th.l{text-align:left}tr.paper td{background:#f7f7f7}tr.first td{border-top:2px solid #99a}
td.diff{background:#ffd7a8;font-weight:bold}
.holds{color:#0a6b2a;font-weight:bold}.nothold{color:#b0151b;font-weight:bold}.na{color:#777}
figure{margin:1.2em 0}figure img{max-width:100%;border:1px solid #ddd}figcaption{font-size:.9em;color:#444}
code{background:#f2f2f5;padding:0 .2em}.small{font-size:.85em;color:#555}
"""


def _data_uri(path: Path) -> str:
    return "data:image/png;base64," + base64.b64encode(Path(path).read_bytes()).decode("ascii")


def _html(ctx) -> str:
    e = html.escape
    n = ctx["resolution"]
    H = ["<!DOCTYPE html>", "<html lang=\"en\"><head><meta charset=\"utf-8\">",
         "<title>vsmlab reproduction report</title>", f"<style>{_CSS}</style></head><body>",
         "<h1>vsmlab reproduction report</h1>",
         "<p>Stoeffler, Kumar, Müller: <em>A Comparative Study on 2-DOF Variable Stiffness Mechanisms</em>, "
         f"recomputed with vsmlab {e(_pkg_version('vsmlab'))} on {_dt.datetime.now().strftime('%Y-%m-%d %H:%M')} "
         f"(<code>vsmlab reproduce --resolution {n}</code>). Every number below is computed when the report is "
         "written.</p>",
         "<h2>Summary</h2><ul>"]
    H += [f"<li>{e(s)}</li>" for s in _summary_lines(ctx)]
    H += ["</ul>", "<h2>Table 1: wssm, the paper's and ours</h2>",
          "<p>Columns are kinematic solutions, leg 1 first and varying fastest (an n-leg design uses the first "
          f"2<sup>n</sup> columns and the first n digits). Ours at N = {n}. "
          f"<span style=\"background:#ffd7a8;font-weight:bold\">Highlighted</span>: |ours &minus; paper| &gt; "
          f"{DIFF_THRESHOLD} (hover a cell for the difference). &ldquo;mean&rdquo; is over the design's "
          "solutions. R&#770; marks an actuated joint, R&#770;&sup2; a VIA.</p>"]
    cols = ["".join(map(str, c)) for c in _columns()]
    for g, (r, l, el) in PAPER_GEOMETRIES.items():
        H += [f"<h3>Geometry {g}: r = {r:g}, l = {l:g}, e = {el:g}</h3>", "<table><tr><th class=l>design</th>"
              "<th class=l>numbers</th>" + "".join(f"<th>{c}</th>" for c in cols) + "<th>mean</th></tr>"]
        for d, source, cells, mean in _table_rows(ctx, g):
            cls = ["paper first"] if source == PAPER_SOURCE else []
            tds = "".join(f"<td class=diff title=\"{e(t)}\">{e(x)}</td>" if m else
                          (f"<td title=\"{e(t)}\">{e(x)}</td>" if t else f"<td>{e(x)}</td>") for x, m, t in cells)
            H.append(f"<tr class=\"{' '.join(cls)}\"><td class=l>{e(_pretty(d))} <span class=small>{e(d)}</span>"
                     f"</td><td class=l>{e(source)}</td>{tds}<td>{e(mean)}</td></tr>")
        H.append("</table>")
        H += [f"<p class=small>Workspace size (ours; points / area at N = {n}; the same for both preload "
              "spaces)</p><table><tr><th class=l>design</th>" + "".join(f"<th>{c}</th>" for c in cols) + "</tr>"]
        for d, cells in _area_rows(ctx, g):
            H.append(f"<tr><td class=l>{e(d)}</td>" + "".join(f"<td>{e(c)}</td>" for c in cells)
                     + "<td>-</td>" * (len(cols) - len(cells)) + "</tr>")
        H.append("</table>")
    H.append("<h3>Largest differences</h3>")
    for source in (OURS_CONSISTENT, OURS_PAPER):
        H += [f"<p>{e(source)}:</p><table><tr><th class=l>geometry</th><th class=l>design</th>"
              "<th class=l>solution</th><th>paper</th><th>ours</th><th>ours &minus; paper</th></tr>"]
        for d in _largest(ctx, source):
            H.append(f"<tr><td class=l>{d.geometry}</td><td class=l>{e(d.design)}</td><td class=l>"
                     f"{list(d.solution)}</td><td>{d.paper:.2f}</td><td>{_fmt(d.ours)}</td><td>{d.delta:+.3f}</td></tr>")
        H.append("</table>")
    H += ["<h2>Errata (SPEC section 9) and what they change</h2>", "<ol>"]
    H += [f"<li><strong>{e(t)}.</strong> {e(x)}</li>" for t, x in _errata(_via_value())]
    H += ["</ol>", "<h2>The paper's design conclusions, checked</h2>",
          "<p>Each statement of the paper's Section 4 is evaluated on the paper's printed numbers and on ours "
          "(both preload spaces).</p>",
          "<table><tr><th class=l>claim</th><th class=l>geometry</th><th class=l>numbers</th>"
          "<th class=l>verdict</th><th class=l>the numbers</th></tr>"]
    for claim, comparison, g, cs in _conclusion_groups(ctx):
        for i, c in enumerate(cs):
            cls = {True: "holds", False: "nothold", None: "na"}[c.holds]
            lead = (f"<td class=l rowspan={len(cs)}><strong>{e(claim)}</strong><br><span class=small>comparison: "
                    f"{e(comparison)}</span></td><td class=l rowspan={len(cs)}>{e(g)}</td>") if i == 0 else ""
            H.append(f"<tr class=\"{'first' if i == 0 else ''}\">{lead}<td class=l>{e(c.source)}</td>"
                     f"<td class=l><span class={cls}>{e(c.verdict)}</span></td><td class=l>{e(c.numbers)}</td></tr>")
    H.append("</table>")
    H += ["<h2>Net force left by the paper's preload</h2>",
          "<p>|A<sup>T</sup>&tau;| at the maximum-stiffness solution with the <code>paper</code> preload space "
          f"(ker(J)), over the workspace of kinematic solution all 1s, N = {n}. Units: spring torque per unit "
          f"length (the torque capacity of one spring is s(&pi;) = {paper_spring().torque_max:.2f}). The consistent "
          "preload leaves exactly zero.</p>",
          "<table><tr><th class=l>geometry</th><th class=l>design</th><th>points</th><th>mean</th><th>median</th>"
          "<th>max</th></tr>"]
    for f in ctx["net"]:
        H.append(f"<tr><td class=l>{f.geometry}</td><td class=l>{e(f.design)}</td><td>{f.points}</td>"
                 f"<td>{f.mean:.4g}</td><td>{f.median:.4g}</td><td>{f.max:.4g}</td></tr>")
    H += ["</table>", "<h2>Figures</h2>"]
    for f in ctx["figures"]:
        H.append(f"<figure><h3>{e(f['title'])}</h3><img alt=\"{e(f['title'])}\" src=\"{_data_uri(f['path'])}\">"
                 f"<figcaption>{e(f['caption'])} (file <code>{e(f['path'].name)}</code>)</figcaption></figure>")
    H += ["<h2>Settings</h2><table>"] + [f"<tr><td class=l>{e(k)}</td><td class=l>{e(v)}</td></tr>"
                                         for k, v in _settings(ctx)]
    H += ["</table><h2>Versions</h2><table>"] + [f"<tr><td class=l>{e(k)}</td><td class=l>{e(v)}</td></tr>"
                                                 for k, v in _versions()]
    steps, total, tabs = _timing_rows(ctx)
    H += ["</table><h2>Wall time</h2><table><tr><th class=l>step</th><th>seconds</th></tr>"]
    H += [f"<tr><td class=l>{e(name)}</td><td>{t:.2f}</td></tr>" for name, t in steps]
    H += [f"<tr><td class=l><strong>total (before writing the files)</strong></td><td>{total:.2f}</td></tr>",
          "</table>"]
    if total > 0:
        H.append(f"<p>The four tables take {tabs:.1f} s of {total:.1f} s ({tabs / total:.0%}).</p>")
    H.append("</body></html>")
    return "\n".join(H) + "\n"
