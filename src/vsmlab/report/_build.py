"""Writing the reproduction report: compute, draw, build the document, render, write (issue 4).

:func:`write_report` computes Table 1 (:func:`vsmlab.analysis.stiffness_table`) for both paper geometries
(:data:`vsmlab.model.PAPER_GEOMETRIES`) under both preload spaces (``consistent`` and ``paper``), compares
them with the paper and checks its design conclusions (:mod:`vsmlab.analysis`), measures the net force the
``paper`` preload leaves, draws the figures (:mod:`vsmlab.viz`), builds one document
(:func:`~vsmlab.report.build_document`) and writes it as ``report.md`` and as a self-contained
``report.html`` next to the PNG files.
"""

from __future__ import annotations

import contextlib
import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

from ..analysis import (CONDITION_CUTOFF, DEFAULT_RESOLUTION, FIGURE_CELLS, ORIENTATION_RESOLUTION, OURS_CONSISTENT,
                        OURS_PAPER, PAPER_SOURCE, check_cells, check_conclusions, check_resolution, compare_tables,
                        orientation_map, paper_preload_net_force, paper_table1, stiffness_table)
from ..errors import OptionError
from ..io import atomic_write
from ..model import DESIGN_IDS, DESIGNS, PAPER_GEOMETRIES, design, solutions
from ._document import Figure, LoadedTables, PlatformTables, build_document
from ._render import render_html, render_markdown

__all__ = ["ReportResult", "write_report", "prepare_output_dir", "tables_under_load_resolution", "SV_MAP_GEOMETRY", "REPORT_LOADS",
           "LOADED_RESOLUTION",
           "PLATFORM_RADIUS", "PLATFORM_DESIGNS", "PLATFORM_ORIENTATIONS", "ORIENTATION_MAP", "ORIENTATION_FIGURE_RESOLUTION",
           "grid_caption", "reproduce_command"]

#: The geometry of the figure of the ``sv`` maps of the six designs.
SV_MAP_GEOMETRY = "A"
#: The loads of the section "Table 1 under a load": a downward payload and a sideways push of the same size.
REPORT_LOADS = ((0.0, -5.0), (5.0, 0.0))
#: Grid points per axis of the tables under a load: Table 1's grid (the certified branch and bound takes some
#: 2.5 s per geometry and load there on 2 cores).
LOADED_RESOLUTION = 201


def tables_under_load_resolution(resolution: int, given: int | None = None) -> int:
    """Grid points per axis of the tables under a load: ``given``, or by default the smaller of ``resolution``
    (Table 1's) and :data:`LOADED_RESOLUTION`.

    Raises
    ------
    ResolutionError
        If the result is out of range.
    """
    return check_resolution(min(resolution, LOADED_RESOLUTION) if given is None else given)
#: Cells across the fitted grids of the sv maps under a load: the certified branch and bound costs some 0.1 ms
#: per pose, so 150 cells (about 75,000 poses over the six designs) take some 10 s on 2 cores, 80 took 3.5 s.
LOADED_FIGURE_CELLS = 150
#: The section "3-DOF" (issue 15): the platform radius, the designs on it, the orientations in degrees, and the
#: design and geometry of its orientation map.
PLATFORM_RADIUS = 0.1
PLATFORM_DESIGNS = ("2R^R^R", "4R^RR")
PLATFORM_ORIENTATIONS = (0.0, 30.0)
ORIENTATION_MAP = ("4R^RR", "B")
#: Grid points per axis of the report's orientation map: three times as fine as the default of ``vsmlab map``
#: (:data:`~vsmlab.analysis.ORIENTATION_RESOLUTION`, 101), where the map was 28 squares across and the singular
#: orientations isolated pixels; at 301 they show as the lines they lie on.  Measured on 2 busy cores, in a
#: fresh process (import, map and figure): 6.8 s CPU and 650 MB at 301, against 2.5 s and 250 MB at 101.
ORIENTATION_FIGURE_RESOLUTION = 301


@dataclass(frozen=True)
class ReportResult:
    """What :func:`write_report` wrote and computed.

    Parameters
    ----------
    out_dir, markdown, html : Path
        The output folder and the two report files.
    figures : tuple of Path
        The PNG files.
    timings : tuple of (str, float)
        Wall time in seconds of each step, in order.
    total_seconds : float
        Wall time of the whole call.
    resolution : int
        Grid points per axis of every workspace.
    tables : dict
        ``tables[space][geometry]`` -> :class:`~vsmlab.analysis.StiffnessTable`, space in
        ``("consistent", "paper")``, geometry in ``("A", "B")``.
    paper : dict
        ``paper[geometry]`` -> the paper's Table 1 (:func:`~vsmlab.analysis.paper_table1`).
    differences : tuple of Difference
        Both of our sources against the paper.
    conclusions : tuple of Conclusion
        The paper's, then ours with each preload space.
    net_forces : tuple of NetForce
        Of the ``paper`` preload, one per geometry and design.
    loaded : LoadedTables or None
        Table 1 under the loads (None when ``loads`` was empty).
    platform : PlatformTables or None
        The 3-DOF section's tables (None when ``platform`` was 0).

    See Also
    --------
    write_report : makes it.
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
    loaded: LoadedTables | None = field(default=None, repr=False)
    platform: PlatformTables | None = field(default=None, repr=False)


class _Clock:
    """Wall time of named steps: ``with clock.step(name): ...`` appends ``(name, seconds)`` to ``steps``."""

    def __init__(self):
        self.steps = []

    @contextlib.contextmanager
    def step(self, name):
        t0 = time.perf_counter()
        try:
            yield
        finally:
            self.steps.append((name, time.perf_counter() - t0))


def prepare_output_dir(out_dir) -> Path:
    """Create the output folder if missing and check that it is a writable folder.

    Parameters
    ----------
    out_dir : str or Path
        The folder.

    Returns
    -------
    Path
        The folder, existing and writable.

    Raises
    ------
    OptionError
        If it exists and is not a folder, cannot be created, or is not writable.

    See Also
    --------
    write_report : calls it first.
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


def write_report(out_dir="out", *, resolution: int = DEFAULT_RESOLUTION, progress: bool = False,
                 figure_cells: int = FIGURE_CELLS, loads=REPORT_LOADS,
                 loaded_resolution: int | None = None, platform: float = PLATFORM_RADIUS) -> ReportResult:
    """Compute everything, draw the figures and write ``report.md`` and ``report.html`` into ``out_dir``.

    Parameters
    ----------
    out_dir : str or Path, optional
        Output folder (created if missing, default ``out``).
    resolution : int, optional
        Grid points per axis of every workspace of the tables and the net force (default 201, as the
        paper's tables).
    progress : bool, optional
        Progress bars on stderr over the table cells (only on a terminal).
    figure_cells : int, optional
        The maps (Figure 4, the sv maps) are drawn on grids fitted to each workspace with this many square
        cells across (default :data:`~vsmlab.analysis.FIGURE_CELLS`, 300); their captions say so.
    loads : sequence of (float, float), optional
        The loads of the section "Table 1 under a load" (default :data:`REPORT_LOADS`); empty: no such
        section.  Each table covers both geometries, consistent preload; a row without a load is added.
    loaded_resolution : int, optional
        Grid points per axis of the tables under a load (default the smaller of ``resolution`` and
        :data:`LOADED_RESOLUTION`, 201).
    platform : float, optional
        The platform radius of the section "3-DOF" (default :data:`PLATFORM_RADIUS`, 0.1): wssm of
        :data:`PLATFORM_DESIGNS` at the orientations :data:`PLATFORM_ORIENTATIONS`, both geometries, at
        ``resolution``, and the orientation map of :data:`ORIENTATION_MAP`; 0: no such section.

    Returns
    -------
    ReportResult
        The files written and everything computed.

    Raises
    ------
    OptionError
        If ``out_dir`` cannot be created or is not a folder.
    ResolutionError
        If ``resolution`` is out of range.

    See Also
    --------
    build_document, render_markdown, render_html : the steps after the computation.
    vsmlab.analysis.compare_tables, vsmlab.analysis.check_conclusions : the comparison with the paper.
    """
    t_start = time.perf_counter()
    n = check_resolution(resolution)
    n_loaded = tables_under_load_resolution(n, loaded_resolution)
    loads = tuple((float(f[0]), float(f[1])) for f in loads)
    map_cells = check_cells(figure_cells)
    out = prepare_output_dir(out_dir)
    clock = _Clock()
    paper = paper_table1()
    tables = {"consistent": {}, "paper": {}}
    cells = sum(len(solutions(DESIGNS[d].n_legs)) for d in DESIGN_IDS)
    for space in ("consistent", "paper"):
        for g, (r, l, e) in PAPER_GEOMETRIES.items():
            with clock.step(f"Table 1, geometry {g}, {space} preload ({cells} cells)"):
                tables[space][g] = stiffness_table(DESIGN_IDS, r=r, l=l, e=e, resolution=n, space=space,
                                                   progress=progress)
    loaded = None
    if loads:
        loaded_tables = {}
        for f in ((0.0, 0.0),) + tuple(f for f in loads if f != (0.0, 0.0)):
            loaded_tables[f] = {}
            for g, (r, l, e) in PAPER_GEOMETRIES.items():
                with clock.step(f"Table 1 under load ({f[0]:g}, {f[1]:g}), geometry {g}, N = {n_loaded}"):
                    loaded_tables[f][g] = stiffness_table(DESIGN_IDS, r=r, l=l, e=e, resolution=n_loaded,
                                                          space="consistent", load=f, progress=progress)
        loaded = LoadedTables(n_loaded, tuple(loaded_tables), loaded_tables, SV_MAP_GEOMETRY)
    platform_tables = None
    if platform:
        by_phi = {}
        for phi in PLATFORM_ORIENTATIONS:
            by_phi[phi] = {}
            for g, (r, l, e) in PAPER_GEOMETRIES.items():
                with clock.step(f"3-DOF: platform a = {platform:g} at phi = {phi:g} deg, geometry {g}, N = {n}"):
                    by_phi[phi][g] = stiffness_table(PLATFORM_DESIGNS, r=r, l=l, e=e, resolution=n,
                                                     space="consistent", progress=progress, platform=platform,
                                                     orientation=math.radians(phi))
        platform_tables = PlatformTables(float(platform), n, PLATFORM_ORIENTATIONS, PLATFORM_DESIGNS, by_phi,
                                         *ORIENTATION_MAP)
    with clock.step("conclusions and differences"):
        conclusions = (check_conclusions(paper, source=PAPER_SOURCE)
                       + check_conclusions(tables["consistent"], source=OURS_CONSISTENT)
                       + check_conclusions(tables["paper"], source=OURS_PAPER))
        differences = (compare_tables(tables["consistent"], paper, source=OURS_CONSISTENT)
                       + compare_tables(tables["paper"], paper, source=OURS_PAPER))
    with clock.step("net force of the paper preload (solution all 1s, 12 workspaces)"):
        net = paper_preload_net_force(DESIGN_IDS, resolution=n)
    figures = tuple(draw_figures(out, n, map_cells, clock, loaded)) + tuple(_draw_platform_figures(out, platform_tables,
                                                                                                   clock))
    with clock.step("write report.md and report.html"):
        md_path, html_path = out / "report.md", out / "report.html"
        # the timing table inside the files lists every step up to here; the write itself is in the result
        doc = build_document(resolution=n, tables=tables, paper=paper, conclusions=conclusions,
                             differences=differences, net_forces=net, figures=figures, timings=tuple(clock.steps),
                             total_seconds=time.perf_counter() - t_start, loaded=loaded, platform=platform_tables,
                             command=reproduce_command(out_dir, n, n_loaded, figure_cells=map_cells, loads=loads,
                                                       platform=platform))
        for path, text in ((md_path, render_markdown(doc)), (html_path, render_html(doc))):
            with atomic_write(path) as fh:
                fh.write(text)
        for path in [md_path, html_path] + [f.path for f in figures]:
            _make_readable(path)
    return ReportResult(out, md_path, html_path, tuple(f.path for f in figures), tuple(clock.steps),
                        time.perf_counter() - t_start, n, tables, paper, differences, conclusions, net, loaded,
                        platform_tables)


def _make_readable(path: Path):
    """Give an output file the permissions of a normally created file (temporary files are 0600)."""
    umask = os.umask(0)
    os.umask(umask)
    try:
        os.chmod(path, 0o666 & ~umask)
    except OSError:
        pass


def draw_figures(out: Path, n: int, cells: int, clock: _Clock, loaded: LoadedTables | None = None) -> list:
    """Draw and save the figures into ``out``; returns their document nodes, in order."""
    from .. import viz  # Matplotlib is imported only when figures are drawn

    figs = []

    def save(fig, name, title, caption):
        path = out / name
        _print_width(fig, name)
        viz.save_figure(fig, path, dpi=FIGURE_DPI)
        figs.append(Figure(title, caption, path))

    rA, lA, eA = PAPER_GEOMETRIES["A"]
    with clock.step("design overview and base geometry"):
        save(viz.design_overview(rA, lA, eA), "design_overview.png", "The six designs (the paper's Figure 1)",
             f"All six designs drawn at geometry A (r = {rA:g}, l = {lA:g}, e = {eA:g}); single arrow: SEA, "
             "double arrow: VIA.")
        save(viz.base_geometry_figure(eA), "base_geometry.png", "Base geometry (the paper's Figure 3)",
             f"Bases on the circle of radius e = {eA:g} about the workspace origin, for 2, 3 and 4 legs, with the "
             "parameters r, l and e.")
    rB, lB, eB = PAPER_GEOMETRIES["B"]
    with clock.step("Figure 4 (4R^RR, geometry B, solution 1-1-1-1)"):
        save(viz.figure4(r=rB, l=lB, e=eB, solution=(1, 1, 1, 1), cells=cells), "figure4.png",
             "Figure 4: minimised and maximised ln det K_x of 4R^RR",
             f"4R^RR, r = {rB:g}, l = {lB:g}, e = {eB:g} (geometry B), kinematic solution 1-1-1-1, "
             "consistent preload: minimised (left) and maximised (right) ln det K_x on one colour scale, "
             f"as the paper's Figure 4. {grid_caption(cells, n)}")
    g = SV_MAP_GEOMETRY
    rS, lS, eS = PAPER_GEOMETRIES[g]
    with clock.step(f"sv maps of the six designs (geometry {g}, solution all 1s)"):
        fig, vmin, vmax = viz.sv_maps_figure(DESIGN_IDS, r=rS, l=lS, e=eS, space="consistent", geometry=g,
                                             cells=cells)
        save(fig, f"sv_maps_{g}.png", "Stiffness variation sv of every design",
             f"sv = ln det K_max - ln det K_min over the workspace of each design, geometry {g} "
             f"(r = {rS:g}, l = {lS:g}, e = {eS:g}), kinematic solution all 1s, consistent preload, "
             f"one colour scale for all six ({vmin:.2f} to {vmax:.2f}); grey: poses the condition filter drops "
             f"(condition index < {CONDITION_CUTOFF:g}), the singular curve of the VIA designs. "
             f"{grid_caption(cells, n)}")
    under = [f for f in (loaded.loads if loaded else ()) if f != (0.0, 0.0)]
    if under:
        f = under[0]
        c = min(cells, LOADED_FIGURE_CELLS)
        with clock.step(f"sv maps under load ({f[0]:g}, {f[1]:g}) (geometry {g}, solution all 1s)"):
            fig, vmin, vmax = viz.sv_maps_figure(DESIGN_IDS, r=rS, l=lS, e=eS, space="consistent", geometry=g,
                                                 cells=c, load=f)
            save(fig, f"sv_maps_{g}_load.png", f"Stiffness variation sv under the load ({f[0]:g}, {f[1]:g})",
                 f"As the sv maps above, with the end-effector load f = ({f[0]:g}, {f[1]:g}) held by the springs "
                 f"(certified branch and bound); pink: poses where the springs cannot hold it; the darkest colour "
                 f"beside the singular curve of the VIA designs: sv below the scale, as holding the load there "
                 f"takes large joint torques (the legend counts both). One colour scale for all six "
                 f"({vmin:.2f} to {vmax:.2f}). Grids fitted to each workspace, {c} cells across (coarser than "
                 f"the unloaded maps: a loaded pose costs some 0.1 ms).")
    return figs


def _draw_platform_figures(out: Path, pt: PlatformTables | None, clock: _Clock) -> list:
    """The orientation map of the section "3-DOF" (none without it)."""
    if pt is None:
        return []
    from .. import viz  # Matplotlib is imported only when figures are drawn

    d, g = pt.map_design, pt.map_geometry
    r, l, e = PAPER_GEOMETRIES[g]
    n = ORIENTATION_FIGURE_RESOLUTION
    with clock.step(f"orientation map ({d}, geometry {g}, platform a = {pt.radius:g}, N = {n})"):
        om = orientation_map(design(d, r=r, l=l, e=e, platform=pt.radius), resolution=n)
        path = out / "orientation_map.png"
        viz.save_figure(_print_width(viz.plot_orientation_map(om), path.name), path, dpi=FIGURE_DPI)
    step = math.degrees(om.step)
    cell = float(om.xs[1] - om.xs[0])
    return [Figure(f"Orientation map of {d} on a platform",
                   f"{d}, geometry {g} (r = {r:g}, l = {l:g}, e = {e:g}), platform radius a = {pt.radius:g}, "
                   f"kinematic solution all 1s: at each position (x, y) of the paper grid (N = {n}, cell side "
                   f"{cell:.3g}; vsmlab map uses N = {ORIENTATION_RESOLUTION} unless given --resolution), "
                   f"the orientations phi (sampled every {step:g} degrees) at which the pose is in the workspace "
                   "(every leg reaches its attachment point, condition index at least "
                   f"{CONDITION_CUTOFF:g}). Left: the span of the longest interval of such phi; right: its centre. "
                   "Hatched grey: every orientation is reachable (the platform can turn all the way round). "
                   "Red: a near-singular orientation, reached by every leg but below the "
                   "condition filter, splits the reachable range; the singular orientations lie on curves in "
                   "(x, y, phi), and the 2-degree sampling catches them at points along their projections.", path)]


#: The width in inches of the report's figures that are drawn wider than they are printed: a figure fills the
#: text width of an A4 page (7.5 inches) in print, so text of size s prints at s * 7.5 / width.  At these widths
#: the figures' 10 pt text prints at 7 to 8 pt (at 11.5 to 12.5 inches it was about 5 pt).
PRINT_WIDTHS = {"figure4.png": 9.0, "design_overview.png": 10.5, "base_geometry.png": 10.5,
                "orientation_map.png": 10.0}

#: Resolution of the report's PNG files: 200 dpi at 9 to 10.5 inches, about 2000 pixels across (as many as
#: 150 dpi gave the wider figures before), some 270 dpi when printed.
FIGURE_DPI = 200


def _print_width(fig, name: str):
    """Shrink ``fig`` to its width in :data:`PRINT_WIDTHS` (keeping its aspect ratio; the layout engine lays it
    out again when it is saved); the other figures are drawn at their printed width already."""
    width = PRINT_WIDTHS.get(name)
    if width is not None:
        w, h = fig.get_size_inches()
        if w > width:
            fig.set_size_inches(width, h * width / w)
    return fig


def reproduce_command(out_dir, resolution: int, loaded_resolution: int, *, figure_cells: int = FIGURE_CELLS,
                      loads=REPORT_LOADS, platform: float = PLATFORM_RADIUS) -> str | None:
    """The ``vsmlab reproduce`` command that writes the same report, for its first paragraph (the report said
    ``--resolution 201`` where ``make reproduce`` had run ``--output out``).

    Parameters
    ----------
    out_dir : str or os.PathLike
        The output folder, as given.
    resolution, loaded_resolution : int
        Points per axis of Table 1 and of the tables under a load.
    figure_cells, loads, platform
        As :func:`write_report`; the command line cannot set them.

    Returns
    -------
    str or None
        None when ``figure_cells``, ``loads`` or ``platform`` are not the command's (a call from Python).
    """
    if (figure_cells, tuple(tuple(map(float, f)) for f in loads), platform) != (FIGURE_CELLS, REPORT_LOADS,
                                                                                 PLATFORM_RADIUS):
        return None
    return (f"vsmlab reproduce --output {os.fspath(out_dir)} --resolution {resolution} "
            f"--loaded-resolution {loaded_resolution}")


def grid_caption(cells: int, n: int) -> str:
    """Which grid a map of the report used: the caption under Figure 4 and the sv maps.

    Parameters
    ----------
    cells : int
        Square cells across the fitted grid of the maps.
    n : int
        Points per axis of the paper grid of the tables.

    Returns
    -------
    str
    """
    return (f"Drawn on a grid fitted to the workspace's bounding box, {cells} square cells across (the cell "
            f"size is in the figure's title); the tables' wssm use the paper grid N = {n}.")
