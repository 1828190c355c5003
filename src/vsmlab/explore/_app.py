"""The explorer's page: Bokeh widgets and plots, and the callbacks that connect them to :mod:`._state`.

One :class:`Explorer` per browser tab (Bokeh server session).  Every callback reads the widgets, calls the
plain functions of :mod:`vsmlab.explore._state` and copies the results into the page's data sources; an
error of any kind becomes one line in the page (:func:`~vsmlab.explore._state.error_line`), never a crashed
session.  The callbacks are ordinary methods, so tests drive them on a :class:`bokeh.document.Document`
without a browser.
"""

from __future__ import annotations

import base64
import html
import math
import sys
import threading
import time
import traceback
from dataclasses import dataclass
from functools import partial

import numpy as np

from bokeh.events import DoubleTap, Pan, PanStart, Tap
from bokeh.layouts import column, row
from bokeh.models import (Button, CheckboxGroup, ColorBar, ColumnDataSource, CustomJS, Div, FactorRange,
                          LinearColorMapper, NumericInput, Range1d, Select, Slider, Span, TextInput, LabelSet)
from bokeh.palettes import Viridis256
from bokeh.plotting import figure

from .._constants import DEFAULT_GEOMETRY, DIRECTION_QUANTITIES
from .._shared import percentile_text, robust_limits, solution_text
from ..errors import InputError, OptionError
from ..model import DESIGN_IDS, Mechanism, parse_solution, solutions
from ._downloads import DOWNLOADS, download
from ._drawing import ELLIPSE_COLOURS, drawing_unit, ellipse_outlines, ellipse_scale, mechanism_shapes
from ._state import (DEFAULT_N, FILE_DESIGN, GRIDS, QUANTITY_TEXT, MapResult, PoseState, compute_map, compute_pose,
                     design_choices, error_line, explorer_mechanism, initial_pose, is_slow, preview_points,
                     quantities)

__all__ = ["ExplorerOptions", "Explorer", "numbers_html", "status_html", "parse_pose_text", "make_document",
           "number_cell"]

#: Points-across choices of the map grid.
N_CHOICES = (51, 101, 151, 201)
#: Slider ranges of r, l, e of a paper design, and of the scale factors of a mechanism file.
DESIGN_RANGE = (0.05, 1.5, 0.005)
FACTOR_RANGE = (0.25, 2.5, 0.005)
#: Steps across a preload slider's range.
PRELOAD_STEPS = 400


@dataclass(frozen=True)
class ExplorerOptions:
    """What the page starts with (from the command line).

    Attributes
    ----------
    design : str
        A design id, or :data:`~vsmlab.explore._state.FILE_DESIGN` with ``mechanism``.
    geometry : tuple of float
        ``(r, l, e)`` of a design (a file starts at scale factors 1).
    solution : tuple of int or None
        Default all 1.
    mechanism : Mechanism or None
        The mechanism of ``--mechanism FILE``.
    quantity, grid : str
    n : int
        Map points across.
    """

    design: str = "4R^RR"
    geometry: tuple = DEFAULT_GEOMETRY
    solution: tuple | None = None
    mechanism: Mechanism | None = None
    quantity: str = "sv"
    grid: str = "fitted"
    n: int = DEFAULT_N


# --------------------------------------------------------------------------------------------------
# text of the page (plain functions)
# --------------------------------------------------------------------------------------------------
def _fmt(v, digits: int = 6) -> str:
    if v is None:
        return "—"
    v = float(v)
    if math.isnan(v):
        return "nan"
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    return f"{v:.{digits}g}"


def number_cell(key: str, value, digits: int = 6, scale: float | None = None) -> str:
    """A table cell that shows ``value`` rounded and carries it exactly in ``data-value`` (for tests, copy).

    With ``scale`` (the largest magnitude of the matrix the value belongs to), a value below the round-off of
    that scale (:data:`_ROUND_OFF` times it, e.g. ``-3.55e-15`` beside entries of 100) is shown as 0.

    Parameters
    ----------
    key : str
        The cell's ``data-key`` (what the value is: ``"K_xy"``, ``"torque.q1"``).
    value : float or None
    digits : int, optional
        Significant digits shown (default 6).
    scale : float, optional
        The largest magnitude of the value's matrix.

    Returns
    -------
    str
        One ``<td>`` element.
    """
    exact = "" if value is None else repr(float(value))
    shown = _fmt(value, digits)
    if scale is not None and value is not None and math.isfinite(float(value)) and math.isfinite(scale) and \
            abs(float(value)) <= _ROUND_OFF * scale:
        shown = "0"
    return f'<td class="num" data-key="{html.escape(key)}" data-value="{exact}">{shown}</td>'


#: Relative size below which an entry of ``K_x`` is round-off of its largest entry (64 machine epsilons).
_ROUND_OFF = 64 * 2.220446049250313e-16


def numbers_html(pose: PoseState) -> str:
    """The page's table of the numbers at the pose; every number also exact in a ``data-value`` attribute."""
    n = pose.numbers()
    rows = [("r (leg 1)", "r", n["r"]), ("l (leg 1)", "l", n["l"]), ("e (base 1)", "e", n["e"]), ("pose x", "x", n["x"]), ("pose y", "y", n["y"]), ("condition index", "condition_index",
                                                                 n["condition_index"]),
            ("min ln det K_x", "lndet_min", n["lndet_min"]), ("max ln det K_x", "lndet_max", n["lndet_max"]),
            ("sv", "sv", n["sv"]), ("current ln det K_x", "lndet", n["lndet"])]
    out = [f'<table class="vsm-numbers"><tr><th>{html.escape(n["design"])}</th><td data-key="solution">'
           f'solution {html.escape(n["solution"])}</td></tr>']
    out += [f"<tr><th>{html.escape(label)}</th>{number_cell(key, v)}</tr>" for label, key, v in rows]
    for name, K in (("K_x current", n["K"]), ("K_x min", n["K_min"]), ("K_x max", n["K_max"])):
        tag = {"K_x current": "K", "K_x min": "K_min", "K_x max": "K_max"}[name]
        entries = [abs(float(v)) for row in K for v in row if v is not None and math.isfinite(float(v))]
        scale = max(entries) if entries else None
        out.append(f"<tr><th>{name} (xx, xy, yy)</th>" + "".join(
            number_cell(f"{tag}_{ij}", K[i][j], 5, scale) for ij, (i, j) in (("xx", (0, 0)), ("xy", (0, 1)),
                                                                       ("yy", (1, 1))))
            + "</tr>")
    if pose.preload.size:
        out.append("<tr><th>preload u</th>"
                   + "".join(number_cell(f"u{k + 1}", v, 5) for k, v in enumerate(n["preload"])) + "</tr>")
    if pose.cocontraction.size:
        out.append("<tr><th>VIA co-contraction</th>" + "".join(
            number_cell(f"lam{k + 1}", v, 4) for k, v in enumerate(n["cocontraction"])) + "</tr>")
    out.append("</table>")
    out.append('<table class="vsm-numbers"><tr><th>joint</th><th>torque</th><th>capacity</th></tr>')
    for c, t in n["torque"].items():
        cap = number_cell("cap." + c, n["torque_capacity"][c], 4)
        out.append(f"<tr><th>{html.escape(c)}</th>{number_cell('torque.' + c, t)}{cap}</tr>")
    out.append('<tr><th>spring</th><th>deflection</th><th>gamma_max</th></tr>')
    for s, g in n["deflection"].items():
        gmax = number_cell("gmax." + s, n["gamma_max"][s], 4)
        out.append(f"<tr><th>{html.escape(s)}</th>{number_cell('gamma.' + s, g)}{gmax}</tr>")
    out.append("</table>")
    return "\n".join(out)


def status_html(mp: MapResult | None, pose: PoseState | None, update_seconds: float | None = None,
                note: str = "") -> str:
    """The timing line of the page: map and pose compute times, the grid, the map's mean."""
    parts = []
    if mp is not None:
        parts.append(f'map <b data-key="map_ms" data-value="{mp.seconds * 1e3!r}">{mp.seconds * 1e3:.1f} ms</b> '
                     f"({html.escape(mp.grid_text)}"
                     + (f", mean {mp.mean:.4g}" if mp.finite.size else "") + ")")
    if pose is not None:
        parts.append(f'pose <b data-key="pose_ms" data-value="{pose.seconds * 1e3!r}">{pose.seconds * 1e3:.1f} ms</b>')
    if update_seconds is not None:
        parts.append(f'last update on the server <b data-key="update_ms" data-value="{update_seconds * 1e3!r}">'
                     f"{update_seconds * 1e3:.1f} ms</b>")
    text = " · ".join(parts)
    if note:
        text += f'<br><span class="vsm-note">{html.escape(note)}</span>'
    return f'<div class="vsm-status">{text}</div>'


def parse_pose_text(text: str) -> tuple:
    """``"x, y"`` -> ``(x, y)``; the message of ``vsmlab point --at`` otherwise."""
    parts = [p for p in str(text).replace(";", ",").split(",") if p.strip() != ""]
    try:
        vals = tuple(float(p) for p in parts)
    except ValueError:
        raise InputError(f"--at {text!r} must be 2 comma-separated numbers") from None
    if len(vals) != 2:
        raise InputError(f"--at {text!r} must be 2 comma-separated numbers, got {len(vals)}")
    if not all(math.isfinite(v) for v in vals):
        raise InputError(f"--at {text!r} must be finite numbers")
    return vals


_DOWNLOAD_JS = """
const d = src.data;
const get = (k) => (d instanceof Map ? d.get(k) : d[k]);  // BokehJS keeps columns in a Map
const name = get("name");
if (!name || name.length == 0) { return; }
const bin = atob(get("b64")[0]);
const bytes = new Uint8Array(bin.length);
for (let i = 0; i < bin.length; i++) { bytes[i] = bin.charCodeAt(i); }
const blob = new Blob([bytes], {type: get("mime")[0]});
const a = document.createElement("a");
a.href = URL.createObjectURL(blob);
a.download = name[0];
document.body.appendChild(a);
a.click();
setTimeout(() => { URL.revokeObjectURL(a.href); a.remove(); }, 2000);
"""

_CSS = """
<style>
.vsm-numbers { border-collapse: collapse; font: 12px/1.35 system-ui, sans-serif; margin-bottom: 6px; }
.vsm-numbers th { text-align: left; font-weight: 500; padding: 1px 8px 1px 0; color: #333; }
.vsm-numbers td.num { text-align: right; font-variant-numeric: tabular-nums; padding: 1px 6px; }
.vsm-status { font: 12px system-ui, sans-serif; color: #333; }
.vsm-error { font: 13px system-ui, sans-serif; color: #b00020; min-height: 1.2em; }
.vsm-note { color: #555; }
</style>
"""


# --------------------------------------------------------------------------------------------------
# the page
# --------------------------------------------------------------------------------------------------
class Explorer:
    """The widgets, plots and callbacks of one page.

    Parameters
    ----------
    options : ExplorerOptions
    doc : bokeh.document.Document, optional
        Where coalesced drag updates are scheduled (a server session's document); without it a drag updates
        at once.

    Attributes
    ----------
    layout : bokeh.models.LayoutDOM
        The page.
    roots : list
        What a document needs: the page and the downloads' data source.
    mech : Mechanism or None
    map : MapResult or None
    pose : PoseState or None
    message : bokeh.models.Div
        The error line (empty when all is well).
    """

    def __init__(self, options: ExplorerOptions = ExplorerOptions(), doc=None):
        self.options = options
        self.doc = doc
        self.base = options.mechanism
        self.mech = None
        self.map = None
        self.pose = None
        self._quiet = False
        self._pending = None
        self._scheduled = False
        self._downloads = 0
        self._depth = 0
        self._generation = 0  # of the map: a slow map computed in the background is shown only if still wanted
        self._ellipse_scale = 0.0
        self._build_widgets()
        self._build_plots()
        self._connect()
        self.layout = self._layout()
        #: The document's roots: the page, and the data source of downloads (drawn by nothing, so a root of its
        #: own, or the browser would never see it change).
        self.roots = [self.layout, self.src_download]
        self._guard(self._start)

    # -- construction ------------------------------------------------------------------------------
    def _build_widgets(self):
        o = self.options
        design = FILE_DESIGN if o.mechanism is not None and o.design in (None, FILE_DESIGN) else o.design
        self.w_design = Select(title="design", value=design, options=design_choices(self.base), width=270)
        lo, hi, step = FACTOR_RANGE if design == FILE_DESIGN else DESIGN_RANGE
        values = (1.0, 1.0, 1.0) if design == FILE_DESIGN else tuple(o.geometry)
        self.w_geometry = [Slider(title=name, start=lo, end=hi, step=step, value=v, width=270, format="0[.]000")
                           for name, v in zip(self._geometry_titles(design), values)]
        self.w_solution = Select(title="kinematic solution", width=270)
        self.w_quantity = Select(title="map quantity", value=o.quantity, width=270,
                                 options=[(q, QUANTITY_TEXT.get(q, q)) for q in quantities()])
        self.w_direction = NumericInput(title="direction d of kdir-range (degrees from x)", value=0.0, mode="float",
                                        width=270, visible=o.quantity in DIRECTION_QUANTITIES)
        self.w_grid = Select(title="map grid", value=o.grid, width=130,
                             options=[("fitted", "fitted"), ("paper", "paper (Table 1)")])  # short: the menu is 130 px
        self.w_n = Select(title="points across", value=str(o.n), width=130,
                          options=[str(v) for v in sorted(set(N_CHOICES) | {int(o.n)})])
        self.w_fx = NumericInput(title="load fx", value=0.0, mode="float", width=130)
        self.w_fy = NumericInput(title="load fy", value=0.0, mode="float", width=130)
        self.w_load_map = CheckboxGroup(labels=["load on the map too (slower: certified path)"], active=[], width=270)
        self.w_pose = TextInput(title="pose x, y (or click / drag in the map)", width=270, css_classes=["vsm-pose"])
        self.preload_box = column(width=270)
        self.w_to_min = Button(label="preload of the min", width=130)
        self.w_to_max = Button(label="preload of the max", width=130)
        self.w_download_kind = Select(title="download", value="figure-png", options=list(DOWNLOADS.items()),
                                      css_classes=["vsm-download-kind"],
                                      width=170)
        self.w_download = Button(label="download", button_type="primary", width=90, css_classes=["vsm-download"])
        self.message = Div(text="", css_classes=["vsm-error"], width=1100)
        self.status = Div(text="", width=640)
        self.numbers = Div(text="", width=430)
        self.u_sliders, self.lam_sliders = [], []

    @staticmethod
    def _geometry_titles(design):
        if design == FILE_DESIGN:
            return ["r × (scale of every r)", "l × (scale of every l)", "e × (bases' spread)"]
        return ["r (proximal link)", "l (distal link)", "e (base radius)"]

    def _build_plots(self):
        self.src_image = ColumnDataSource(dict(image=[], x=[], y=[], dw=[], dh=[]))
        self.src_circle = ColumnDataSource(dict(x=[], y=[]))
        self.src_links = ColumnDataSource(dict(xs=[], ys=[]))
        self.src_ground = ColumnDataSource(dict(xs=[], ys=[]))
        self.src_arcs = ColumnDataSource(dict(xs=[], ys=[], colour=[]))
        self.src_heads = ColumnDataSource(dict(xs=[], ys=[], colour=[]))
        self.src_joints = ColumnDataSource(dict(x=[], y=[]))
        self.src_ee = ColumnDataSource(dict(x=[], y=[]))
        self.src_ellipses = ColumnDataSource(dict(xs=[], ys=[], colour=[], name=[]))
        self.src_download = ColumnDataSource(dict(name=[], mime=[], b64=[], nonce=[]))
        self.mapper = LinearColorMapper(palette=Viridis256, low=0, high=1, nan_color=(0, 0, 0, 0))
        p = figure(width=640, height=600, x_range=Range1d(-1, 1), y_range=Range1d(-1, 1), match_aspect=True,
                   tools="wheel_zoom,reset,save", active_drag=None, active_scroll=None, toolbar_location="above",
                   title="", name="map")
        p.xaxis.axis_label = "x (base-circle diameters)"
        p.yaxis.axis_label = "y (base-circle diameters)"
        p.grid.visible = False
        p.image(image="image", x="x", y="y", dw="dw", dh="dh", source=self.src_image, color_mapper=self.mapper)
        p.line("x", "y", source=self.src_circle, line_dash="dashed", color="#595959")
        p.patches("xs", "ys", source=self.src_ground, fill_color="#d9d9d9", line_color="black")
        p.multi_line("xs", "ys", source=self.src_links, line_width=4, color="#262626")
        p.multi_line("xs", "ys", source=self.src_arcs, line_width=2, color="colour")
        p.patches("xs", "ys", source=self.src_heads, fill_color="colour", line_color="colour")
        p.scatter("x", "y", source=self.src_joints, size=9, fill_color="white", line_color="black")
        p.multi_line("xs", "ys", source=self.src_ellipses, line_width=4.5, color="#1a1a1a")
        p.multi_line("xs", "ys", source=self.src_ellipses, line_width=2.5, color="colour", legend_field="name")
        p.scatter("x", "y", source=self.src_ee, size=14, fill_color="#ff7f0e", line_color="black")
        p.legend.location = "top_right"
        p.legend.label_text_font_size = "9pt"
        p.legend.background_fill_color = "#cfcfcf"
        p.legend.background_fill_alpha = 0.85
        self.colorbar = ColorBar(color_mapper=self.mapper, width=12, title="")
        p.add_layout(self.colorbar, "right")
        self.fig_map = p

        self.src_tau = ColumnDataSource(dict(label=[], ratio=[], text=[], tx=[]))
        self.src_gamma = ColumnDataSource(dict(label=[], ratio=[], text=[], tx=[]))
        self.fig_tau = self._bars("joint torque / capacity", self.src_tau, "#1f77b4")
        self.fig_gamma = self._bars("spring deflection / gamma_max", self.src_gamma, "#2ca02c")

    @staticmethod
    def _bars(title, src, colour):
        p = figure(width=430, height=170, y_range=FactorRange(), x_range=Range1d(-1.25, 1.9), title=title,
                   tools="", toolbar_location=None)
        p.hbar(y="label", left=0, right="ratio", height=0.6, source=src, color=colour)
        for at in (-1.0, 1.0):
            p.add_layout(Span(location=at, dimension="height", line_color="#b00020", line_dash="dashed"))
        p.add_layout(LabelSet(x="tx", y="label", text="text", source=src, text_font_size="8pt",
                              y_offset=-5, x_offset=2))
        p.xgrid.visible = False
        return p

    def _connect(self):
        self.w_design.on_change("value", lambda a, o, n: self._guard(self.on_design))
        self.w_solution.on_change("value", lambda a, o, n: self._guard(self.on_geometry))
        for s in self.w_geometry:
            s.on_change("value_throttled", lambda a, o, n: self._guard(self.on_geometry))
        for w in (self.w_quantity, self.w_grid, self.w_n, self.w_direction):
            w.on_change("value", lambda a, o, n: self._guard(self.on_map_options))
        for w in (self.w_fx, self.w_fy):
            w.on_change("value", lambda a, o, n: self._guard(self.on_load))
        self.w_load_map.on_change("active", lambda a, o, n: self._guard(self.on_load))
        self.w_pose.on_change("value", lambda a, o, n: self._guard(self.on_pose_text))
        self.w_to_min.on_click(lambda: self._guard(self.on_extreme, "min"))
        self.w_to_max.on_click(lambda: self._guard(self.on_extreme, "max"))
        self.w_download.on_click(lambda: self._guard(self.on_download))
        for event in (Tap, DoubleTap):  # two quick clicks in different places are a double tap
            self.fig_map.on_event(event, lambda ev: self._guard(self.on_tap, ev.x, ev.y))
        self.fig_map.on_event(PanStart, lambda ev: self._request_pose(ev.x, ev.y))
        self.fig_map.on_event(Pan, lambda ev: self._request_pose(ev.x, ev.y))
        self.src_download.js_on_change("data", CustomJS(args=dict(src=self.src_download), code=_DOWNLOAD_JS))

    def _layout(self):
        head = Div(text=_CSS + "<h3 style='margin:4px 0'>vsmlab explore</h3>"
                   "<div class='vsm-status'>Click or drag in the map to move the end-effector.</div>", width=270)
        controls = column(head, self.w_design, self.w_solution, *self.w_geometry, self.w_quantity, self.w_direction,
                          row(self.w_grid, self.w_n), row(self.w_fx, self.w_fy), self.w_load_map, self.w_pose,
                          self.preload_box, row(self.w_to_min, self.w_to_max),
                          row(self.w_download_kind, column(Div(text="", height=14), self.w_download)), width=290)
        middle = column(self.fig_map, self.status)
        right = column(self.numbers, self.fig_tau, self.fig_gamma)
        return column(self.message, row(controls, middle, right), name="vsmlab-explore")

    # -- plumbing ----------------------------------------------------------------------------------
    def _guard(self, fn, *args):
        """Run a callback; any error becomes the page's one-line message (the session goes on)."""
        hold = self.doc is not None and self._depth == 0
        if hold:  # the browser gets the callback's changes in one message, when it is done
            self.doc.hold("combine")
        self._depth += 1
        self.message.text = ""
        try:
            fn(*args)
        except Exception as exc:  # noqa: BLE001 - nothing may crash the session
            self.message.text = f'<span data-key="error">{html.escape(error_line(exc))}</span>'
            if not isinstance(exc, InputError) and not hasattr(exc, "exit_status"):
                traceback.print_exc(file=sys.stderr)
            return False
        finally:
            self._depth -= 1
            if hold:
                self.doc.unhold()
        return True

    @property
    def solution(self) -> tuple:
        return parse_solution(self.w_solution.value, self.mech.n_legs)

    @property
    def load(self) -> tuple:
        vals = []
        for w, name in ((self.w_fx, "fx"), (self.w_fy, "fy")):
            v = 0.0 if w.value is None else float(w.value)
            if not math.isfinite(v):
                raise InputError(f"--load: {name} must be a finite number")
            vals.append(v)
        return tuple(vals)

    def _set_quiet(self, model, **props):
        self._quiet = True
        try:
            for k, v in props.items():
                setattr(model, k, v)
        finally:
            self._quiet = False

    def _make_mechanism(self):
        vals = [float(s.value) for s in self.w_geometry]
        mech = explorer_mechanism(self.w_design.value, *vals, base=self.base)
        old = self.w_solution.value
        options = [solution_text(s) for s in solutions(mech.n_legs)]
        value = old if old in options else solution_text(parse_solution(self.options.solution, mech.n_legs)) \
            if self.options.solution is not None and self.mech is None else options[0]
        self.mech = mech
        self._set_quiet(self.w_solution, options=options, value=value)

    def _start(self):
        self._make_mechanism()
        self._rebuild_preload_sliders()
        t = time.perf_counter()
        self._update_map()
        self._update_pose(initial_pose(self.mech, self.solution))
        self._show_status(time.perf_counter() - t)

    # -- callbacks ---------------------------------------------------------------------------------
    def on_design(self):
        """A design was picked: geometry sliders to its defaults' kind, first solution, its default pose."""
        file = self.w_design.value == FILE_DESIGN
        lo, hi, step = FACTOR_RANGE if file else DESIGN_RANGE
        titles = self._geometry_titles(self.w_design.value)
        values = (1.0, 1.0, 1.0) if file else tuple(self.options.geometry)
        was_file = self.w_geometry[0].title.startswith("r ×")
        for s, title, v in zip(self.w_geometry, titles, values):
            if was_file != file:
                self._set_quiet(s, start=lo, end=hi, step=step, value=v, title=title)
        t = time.perf_counter()
        self.mech = None
        self._make_mechanism()
        self._rebuild_preload_sliders()
        self.pose = None
        self._clear_pose()
        self._update_map()
        self._update_pose(initial_pose(self.mech, self.solution))
        self._show_status(time.perf_counter() - t)

    def on_geometry(self):
        """A length or the solution changed: the map again, the pose kept if it is still in the workspace."""
        if self._quiet:
            return
        t = time.perf_counter()
        self._make_mechanism()
        try:
            self._update_map()
        except Exception:
            self._clear_pose()
            self.pose = None
            self._show_status(time.perf_counter() - t)
            raise
        note = self._keep_pose()
        self._show_status(time.perf_counter() - t, note)

    def _keep_pose(self) -> str:
        """The pose after a change of the mechanism: the same if reachable, else the default pose."""
        x = None if self.pose is None else self.pose.x
        if x is not None:
            try:
                self._update_pose(x, reuse=False)
                return ""
            except Exception as exc:  # the old pose is not in the new workspace
                why = error_line(exc)
        else:
            why = ""
        x0 = initial_pose(self.mech, self.solution)
        self._update_pose(x0, reuse=False)
        return (f"the pose moved to ({x0[0]:.4g}, {x0[1]:.4g}): " + why) if why else ""

    def on_map_options(self):
        if self._quiet:
            return
        t = time.perf_counter()
        self._update_map()
        self._show_status(time.perf_counter() - t)

    def on_load(self):
        if self._quiet:
            return
        t = time.perf_counter()
        if self.pose is not None:
            self._update_pose(self.pose.x, reuse=False)
        self._update_map()
        self._show_status(time.perf_counter() - t)

    def on_tap(self, x, y):
        """A click in the map: the end-effector there."""
        self.set_pose(x, y)

    def set_pose(self, x, y):
        """Move the end-effector to ``(x, y)`` (the message of ``vsmlab point --at`` if it cannot go there)."""
        t = time.perf_counter()
        self._update_pose((float(x), float(y)), reuse=False)
        self._show_status(time.perf_counter() - t)

    def _request_pose(self, x, y):
        """A drag: the latest position is applied once the server is free (drag events are coalesced)."""
        if x is None or y is None:
            return
        self._pending = (x, y)
        if self.doc is None:
            self._apply_pending()
        elif not self._scheduled:
            self._scheduled = True
            self.doc.add_next_tick_callback(self._apply_pending)

    def _apply_pending(self):
        self._scheduled = False
        if self._pending is not None:
            x, y = self._pending
            self._pending = None
            self._guard(self.set_pose, x, y)

    def on_pose_text(self):
        if self._quiet or not self.w_pose.value.strip():
            return
        self.set_pose(*parse_pose_text(self.w_pose.value))

    def on_preload(self):
        """A preload or co-contraction slider moved."""
        if self._quiet or self.pose is None:
            return
        t = time.perf_counter()
        self._update_pose(self.pose.x, reuse=True)
        self._show_status(time.perf_counter() - t)

    def on_extreme(self, which: str):
        """Set the sliders to the preload (and co-contraction) of the min or the max."""
        if self.pose is None:
            return
        p = self.pose
        u, lam = (p.preload_min, p.cocontraction_min) if which == "min" else (p.preload_max, p.cocontraction_max)
        t = time.perf_counter()
        self._update_pose(p.x, reuse=True, preload=u, cocontraction=lam)
        self._show_status(time.perf_counter() - t)

    def on_download(self):
        """Send the chosen file to the browser."""
        if self.map is None or self.pose is None:
            raise OptionError("nothing to download: the page has no map and pose (fix the message above first)")
        name, mime, data = download(self.w_download_kind.value, self.map, self.pose)
        self._downloads += 1
        self.src_download.data = dict(name=[name], mime=[mime], b64=[base64.b64encode(data).decode("ascii")],
                                      nonce=[self._downloads])
        return name, mime, data

    # -- updates -----------------------------------------------------------------------------------
    def _rebuild_preload_sliders(self):
        d = self.mech.p - 2
        from ..model import VIA
        vias = [c.label for c in self.mech.actuated if isinstance(c.joint, VIA)]
        self.u_sliders = [Slider(title=f"preload u{k + 1}", start=-1, end=1, value=0, step=0.01, width=270,
                                 format="0[.]000") for k in range(d)]
        self.lam_sliders = [Slider(title=f"co-contraction of the VIA {label}", start=0, end=1, value=0, step=0.005,
                                   width=270, format="0[.]000") for label in vias]
        for s in self.u_sliders + self.lam_sliders:
            s.on_change("value", lambda a, o, n: self._guard(self.on_preload))
        kids = self.u_sliders + self.lam_sliders
        if not kids:
            kids = [Div(text="<span class='vsm-status'>no preload: the actuation is not redundant</span>")]
        self.preload_box.children = kids

    def _update_map(self):
        """The map of the widgets' settings: at once, or (a slow map, in a server session) in the background."""
        f = self.load if self.w_load_map.active else None
        q = self.w_quantity.value
        self.w_direction.visible = q in DIRECTION_QUANTITIES
        args = (self.mech, self.solution, q)
        kwargs = dict(grid=self.w_grid.value, n=int(self.w_n.value), load=f,
                      direction=self.w_direction.value if q in DIRECTION_QUANTITIES else None)
        self._generation += 1
        if self.doc is not None and is_slow(q, f, mech=self.mech, grid=self.w_grid.value, n=int(self.w_n.value)):
            gen = self._generation
            n_preview = preview_points(kwargs["n"])
            self._slow_note = (f"computing the map of {q} in the background: every point takes the certified branch "
                               "and bound (seconds to minutes; fewer points across is faster); the pose stays live"
                               + (f"; a preview at {n_preview} points across first" if n_preview else ""))

            def work():
                try:
                    if n_preview:
                        # a coarse map first, certified at its own points, shown while the map is computed
                        preview = compute_map(*args, **dict(kwargs, n=n_preview))
                        self.doc.add_next_tick_callback(partial(self._map_preview, gen, preview, kwargs["n"]))
                        if gen != self._generation:
                            return  # a newer map was asked for meanwhile: this one would not be shown
                    result = compute_map(*args, **kwargs)
                except Exception as exc:  # noqa: BLE001 - shown in the page
                    result = exc
                self.doc.add_next_tick_callback(partial(self._map_done, gen, result))

            threading.Thread(target=work, name="vsmlab-explore-map", daemon=True).start()
            return
        self._slow_note = ""
        try:
            mp = compute_map(*args, **kwargs)
        except Exception:
            self._clear_map()
            raise
        self._apply_map(mp)

    def _map_preview(self, gen, preview: MapResult, n: int):
        """A background map's preview arrived: shown if nothing newer was asked for, the map still to come."""
        if gen != self._generation:
            return
        self._slow_note = (f"a preview of {preview.quantity} at {preview_points(n)} points across (certified at its "
                           f"points); the map at {n} across is computing in the background; the pose stays live")
        self._show_background_map(preview)

    def _map_done(self, gen, result):
        """A background map arrived: shown if nothing newer was asked for."""
        if gen != self._generation:
            return
        self._slow_note = ""
        self._show_background_map(result)

    def _show_background_map(self, result):
        """A map computed in the background (or the exception it raised), drawn under the current pose."""
        def apply():
            if isinstance(result, Exception):
                self._clear_map()
                raise result
            self._apply_map(result)
            if self.pose is not None:
                self._draw_pose(self.pose)
        self._guard(apply)
        self._show_status(result.seconds if not isinstance(result, Exception) else 0.0)

    def _clear_map(self):
        self.map = None
        self.src_image.data = dict(image=[], x=[], y=[], dw=[], dh=[])

    def _apply_map(self, mp: MapResult):
        mech = mp.ws.mechanism
        f = mp.load
        self.map = mp
        self.src_image.data = dict(image=[mp.image], x=[mp.x0], y=[mp.y0], dw=[mp.dw], dh=[mp.dh])
        fin = mp.finite
        # the colour scale of vsmlab map's figures: the 1st-99th percentile where a few points (near a singular
        # pose, the anisotropy's tail) stretch the range, the tails in the end colours
        lo, hi, _, clipped = robust_limits(fin)
        if hi - lo <= 1e-9 * max(1.0, abs(hi)):
            half = max(0.01 * abs(hi), 1e-3)
            lo, hi = lo - half, hi + half
        self.mapper.update(low=lo, high=hi)
        title = QUANTITY_TEXT.get(mp.quantity, mp.quantity)
        self.colorbar.title = f"{title} ({percentile_text()})" if clipped else title  # the bar's height: short
        c = mech.centroid
        radius = float(np.mean(np.linalg.norm(mech.bases - c, axis=1)))
        t = np.linspace(0, 2 * math.pi, 121)
        self.src_circle.data = dict(x=list(c[0] + radius * np.cos(t)), y=list(c[1] + radius * np.sin(t)))
        pts = np.vstack([mech.bases, mp.ws.points, c + radius, c - radius])
        lo_xy, hi_xy = pts.min(axis=0), pts.max(axis=0)
        half = 0.5 * float(np.max(hi_xy - lo_xy)) + 4 * drawing_unit(mech)  # room for the ground marks
        mid = 0.5 * (lo_xy + hi_xy)
        self.fig_map.x_range.update(start=mid[0] - half, end=mid[0] + half)
        self.fig_map.y_range.update(start=mid[1] - half, end=mid[1] + half)
        span = float(np.ptp(mp.ws.points, axis=0).max()) if mp.ws.n_points > 1 else 2 * half
        self._ellipse_scale = ellipse_scale(mp.rng.maximum.K, span)
        self._ellipse_cap = 0.3 * span
        self.fig_map.title.text = (f"{mech.name}, solution {solution_text(mp.ws.solution)}: "
                                   f"{QUANTITY_TEXT.get(mp.quantity, mp.quantity)}"
                                   + (f" (d at {self.w_direction.value:g} deg)" if mp.quantity in DIRECTION_QUANTITIES else "")
                                   + (f", load ({f[0]:g}, {f[1]:g})" if np.any(f != 0) else ""))

    def _slider_values(self):
        return (np.array([s.value for s in self.u_sliders], dtype=float),
                np.array([s.value for s in self.lam_sliders], dtype=float))

    def _update_pose(self, x, *, reuse: bool = False, preload=None, cocontraction=None):
        u, lam = self._slider_values()
        pose = compute_pose(self.mech, self.solution, x, load=self.load,
                            preload=u if preload is None else preload,
                            cocontraction=lam if cocontraction is None else cocontraction,
                            reuse=self.pose if reuse else None)
        self.pose = pose
        self._draw_pose(pose)

    def _clear_pose(self):
        for src in (self.src_links, self.src_ground):
            src.data = dict(xs=[], ys=[])
        for src in (self.src_arcs, self.src_heads):
            src.data = dict(xs=[], ys=[], colour=[])
        self.src_joints.data = dict(x=[], y=[])
        self.src_ee.data = dict(x=[], y=[])
        self.src_ellipses.data = dict(xs=[], ys=[], colour=[], name=[])
        self.src_tau.data = dict(label=[], ratio=[], text=[], tx=[])
        self.src_gamma.data = dict(label=[], ratio=[], text=[], tx=[])
        self.numbers.text = ""

    def _draw_pose(self, pose: PoseState):
        shapes = mechanism_shapes(pose.config)
        self.src_links.data = dict(xs=shapes["links"][0], ys=shapes["links"][1])
        self.src_ground.data = dict(xs=shapes["ground"][0], ys=shapes["ground"][1])
        ax, ay, ac = shapes["arcs"]
        self.src_arcs.data = dict(xs=ax, ys=ay, colour=ac)
        hx, hy, hc = shapes["heads"]
        self.src_heads.data = dict(xs=hx, ys=hy, colour=hc)
        self.src_joints.data = dict(x=shapes["joints"][0], y=shapes["joints"][1])
        self.src_ee.data = dict(x=[shapes["ee"][0]], y=[shapes["ee"][1]])
        names, xs, ys, _ = ellipse_outlines({"min": pose.rng.minimum.K[0], "max": pose.rng.maximum.K[0],
                                             "current": pose.K}, pose.x, self._ellipse_scale,
                                            getattr(self, "_ellipse_cap", 0.3))
        self.src_ellipses.data = dict(xs=xs, ys=ys, colour=[ELLIPSE_COLOURS[n] for n in names],
                                      name=[f"{n} K_x" for n in names])
        coords = [c.label for c in self.mech.actuated]
        ratio = pose.torque / pose.caps
        self.fig_tau.y_range.factors = coords[::-1]
        self.src_tau.data = dict(label=coords, ratio=list(ratio), tx=[1.02] * len(coords),
                                 text=[f"{t:.4g} / {c:.4g}" for t, c in zip(pose.torque, pose.caps)])
        springs = list(self.mech.spring_labels)
        g = pose.deflection / pose.gamma_max
        self.fig_gamma.y_range.factors = springs[::-1]
        self.src_gamma.data = dict(label=springs, ratio=list(g), tx=[1.02] * len(springs),
                                   text=[f"{v:.4g} / {m:.4g}" for v, m in zip(pose.deflection, pose.gamma_max)])
        self.fig_gamma.height = self.fig_tau.height = 60 + 22 * max(len(coords), len(springs))
        self.numbers.text = numbers_html(pose)
        self._set_quiet(self.w_pose, value=f"{pose.x[0]:.6g}, {pose.x[1]:.6g}")
        for s, (lo, hi), v in zip(self.u_sliders, pose.preload_ranges, pose.preload):
            fixed = hi - lo <= 1e-9 * max(1.0, abs(hi))
            end = hi if not fixed else lo + 1e-6
            self._set_quiet(s, start=lo, end=end, step=max((end - lo) / PRELOAD_STEPS, 1e-9), value=float(v),
                            disabled=fixed)
        for s, v in zip(self.lam_sliders, pose.cocontraction):
            self._set_quiet(s, value=float(v))

    def _show_status(self, seconds: float, note: str = ""):
        note = "; ".join(n for n in (note, getattr(self, "_slow_note", "")) if n)
        self.status.text = status_html(self.map, self.pose, seconds, note)


def make_document(doc, options: ExplorerOptions):
    """Fill a Bokeh server document with an :class:`Explorer` (one per browser tab)."""
    app = Explorer(options, doc=doc)
    doc.title = "vsmlab explore"
    for root in app.roots:
        doc.add_root(root)
    return app
