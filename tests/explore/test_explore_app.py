"""The explorer's page without a browser: its callbacks are methods of :class:`vsmlab.explore.Explorer`, driven
here on Bokeh models as the server would (widget changes, plot events), and checked against the library."""

from __future__ import annotations

import base64
import html
import json
import re
import sys

import numpy as np
import pytest

pytest.importorskip("bokeh", reason="the explorer needs Bokeh: pip install 'vsmlab[explore]'")

from bokeh.document import Document  # noqa: E402
from bokeh.events import Pan, PanStart, Tap  # noqa: E402

import vsmlab  # noqa: E402
from vsmlab.analysis import configure, stiffness_range  # noqa: E402
from vsmlab.explore import Explorer, ExplorerOptions, numbers_html  # noqa: E402
from vsmlab.explore._app import parse_pose_text  # noqa: E402
from vsmlab.errors import InputError  # noqa: E402


def page_values(div_text: str) -> dict:
    """``data-key -> float`` of every number a Div shows (the exact ``data-value``)."""
    return {k: float(v) for k, v in re.findall(r'data-key="([^"]+)" data-value="([^"]+)"', div_text)}


def error_of(app) -> str:
    found = re.search(r'data-key="error">(.*?)</span>', app.message.text)
    return "" if found is None else html.unescape(found.group(1))


@pytest.fixture
def app():
    ex = Explorer(ExplorerOptions(design="3R^RR", geometry=(0.5, 0.25, 0.5)))
    doc = Document()  # as in a server session: every model in one document
    for root in ex.roots:
        doc.add_root(root)
    assert error_of(ex) == ""
    return ex


def _library(design_id, geometry, solution, x, load=None):
    cfg = configure(vsmlab.design(design_id, *geometry), [x], solution, strict=True)
    return cfg, stiffness_range(cfg, load=load)


def test_the_first_view_shows_the_librarys_numbers(app):
    assert app.map is not None and app.src_image.data["image"][0].shape == app.map.ws.mask.shape
    vals = page_values(app.numbers.text)
    cfg, rng = _library("3R^RR", (0.5, 0.25, 0.5), (1, 1, 1), (vals["x"], vals["y"]))
    assert vals["lndet_min"] == rng.minimum.lndet[0] and vals["lndet_max"] == rng.maximum.lndet[0]
    assert vals["sv"] == rng.sv[0] and vals["condition_index"] == cfg.condition[0]
    status = page_values(app.status.text)
    assert status["map_ms"] > 0 and status["pose_ms"] > 0
    # the mechanism is drawn: three legs, three SEA marks, the end-effector at the pose
    assert len(app.src_links.data["xs"]) == 3 and len(app.src_arcs.data["xs"]) == 3
    assert app.src_ee.data["x"] == [vals["x"]]
    assert sorted(app.src_ellipses.data["name"]) == ["current K_x", "max K_x", "min K_x"]
    assert len(app.u_sliders) == 1 and not app.lam_sliders


def test_a_click_moves_the_end_effector_and_a_drag_follows(app):
    app.fig_map._trigger_event(Tap(model=app.fig_map, x=0.08, y=-0.05))
    vals = page_values(app.numbers.text)
    assert (vals["x"], vals["y"]) == (0.08, -0.05)
    _, rng = _library("3R^RR", (0.5, 0.25, 0.5), (1, 1, 1), (0.08, -0.05))
    assert vals["lndet_max"] == rng.maximum.lndet[0]
    for x in (0.0, 0.02, 0.04):
        app.fig_map._trigger_event((PanStart if x == 0 else Pan)(model=app.fig_map, x=x, y=0.01))
    assert tuple(app.pose.x) == (0.04, 0.01) and app.w_pose.value == "0.04, 0.01"


def test_a_pose_outside_shows_the_cli_message_and_the_page_goes_on(app, run_cli):
    before = app.pose.x.copy()
    app.w_pose.value = "0.6, 0"
    _, _, err = run_cli("point", "3R^RR", "--at", "0.6,0")
    assert error_of(app) == err.strip()
    assert np.array_equal(app.pose.x, before)  # the last good pose stays
    app.w_pose.value = "0.05, 0.05"
    assert error_of(app) == "" and tuple(app.pose.x) == (0.05, 0.05)
    app.w_pose.value = "zero, 1"
    assert error_of(app) == "vsmlab: error: --at 'zero, 1' must be 2 comma-separated numbers"


def test_a_geometry_slider_recomputes_map_and_pose(app):
    r = app.w_geometry[0]
    r.value = 0.55
    r.trigger("value_throttled", 0.5, 0.55)  # what the browser sends when the slider is released
    assert app.mech.r[0] == 0.55 and error_of(app) == ""
    vals = page_values(app.numbers.text)
    cfg, rng = _library("3R^RR", (0.55, 0.25, 0.5), (1, 1, 1), (vals["x"], vals["y"]))
    assert vals["r"] == 0.55 and vals["lndet_max"] == rng.maximum.lndet[0]
    np.testing.assert_array_equal(app.map.values, vsmlab.analysis.map_quantity(app.mech, (1, 1, 1), "sv",
                                                                               cells=100)[1])


def test_legs_that_never_meet_show_the_cli_message_and_the_page_recovers(app, run_cli, tmp_path):
    e = app.w_geometry[2]
    e.value = 1.4
    e.trigger("value_throttled", 0.5, 1.4)
    _, _, err = run_cli("map", "3R^RR", "--geometry", "0.5,0.25,1.4", "--cells", "100", "--output", tmp_path / "m.png")
    assert error_of(app) == err.strip().splitlines()[-1]
    assert app.map is None and app.src_image.data["image"] == [] and app.src_links.data["xs"] == []
    e.value = 0.5
    e.trigger("value_throttled", 1.4, 0.5)
    assert error_of(app) == "" and app.map is not None and app.pose is not None


def test_the_solution_and_the_design_can_change(app):
    app.w_solution.value = "1-2-1"
    assert app.pose.solution == (1, 2, 1) and app.map.ws.solution == (1, 2, 1) and error_of(app) == ""
    app.w_design.value = "2R^2RR"
    assert app.mech.name == "2R^2RR" and error_of(app) == ""
    assert not app.u_sliders and len(app.lam_sliders) == 2 and app.w_solution.options[0] == "1-1"
    low = app.pose.lndet
    app.lam_sliders[0].value = 1.0
    assert app.pose.lndet > low and app.pose.cocontraction[0] == 1.0
    app.w_quantity.value = "condition"
    assert np.array_equal(app.map.values, app.map.ws.config.condition)


def test_preload_sliders_follow_the_pose_and_reach_the_max(app):
    s = app.u_sliders[0]
    lo, hi = app.pose.preload_ranges[0]
    assert (s.start, s.end) == (lo, hi) and lo < 0 < hi
    s.value = 0.5 * hi
    assert app.pose.preload[0] == 0.5 * hi
    app.w_to_max._trigger_event(_click(app.w_to_max))
    assert app.pose.lndet == pytest.approx(app.pose.lndet_max, abs=1e-9)
    app.set_pose(0.1, 0.1)  # another pose: other ranges, the preload moved into them
    lo2, hi2 = app.pose.preload_ranges[0]
    assert (s.start, s.end) == (lo2, hi2) and lo2 <= app.pose.preload[0] <= hi2


def _click(button):
    from bokeh.events import ButtonClick
    return ButtonClick(model=button)


def test_a_load_changes_the_pose_and_an_impossible_one_says_so(app, run_cli):
    app.w_fy.value = -3.0
    assert error_of(app) == ""
    x = tuple(app.pose.x)
    _, rng = _library("3R^RR", (0.5, 0.25, 0.5), (1, 1, 1), x, load=(0.0, -3.0))
    vals = page_values(app.numbers.text)
    assert vals["lndet_min"] == rng.minimum.lndet[0] and vals["lndet_max"] == rng.maximum.lndet[0]
    assert app.map.load.tolist() == [0.0, 0.0]  # the map takes the load only when asked
    app.set_pose(0.1, 0.0)
    app.w_fy.value = -200.0
    _, _, err = run_cli("point", "3R^RR", "--at", "0.1,0", "--load", "0,-200")
    assert error_of(app) == err.strip()


def test_downloads_reach_the_browsers_data_source(app):
    for kind in ("pose-json", "mechanism-toml", "figure-svg"):
        app.w_download_kind.value = kind
        app.w_download._trigger_event(_click(app.w_download))
        d = app.src_download.data
        data = base64.b64decode(d["b64"][0])
        if kind == "pose-json":
            assert json.loads(data)["lndet_max"] == app.pose.lndet_max and d["mime"] == ["application/json"]
        elif kind == "mechanism-toml":
            assert d["name"] == ["3RhRR_1-1-1.toml"] and b"[[legs]]" in data
        else:
            assert data.lstrip().startswith(b"<?xml")
    assert d["nonce"] == [3]


def test_a_mechanism_file_opens_with_scale_factors(examples_dir):
    mech = vsmlab.load_mechanism(examples_dir / "via-sea-passive.toml")
    ex = Explorer(ExplorerOptions(design="file", mechanism=mech))
    assert error_of(ex) == "" and ex.mech is mech and ex.w_geometry[0].value == 1.0
    assert ex.w_design.options[0][0] == "file" and ex.w_geometry[0].title.startswith("r ×")
    ex.w_design.value = "4R^RR"
    assert ex.w_geometry[0].value == 0.5 and ex.w_geometry[0].title.startswith("r (")


def test_numbers_html_and_pose_text():
    ex = Explorer(ExplorerOptions(design="2R^R^R"))
    vals = page_values(numbers_html(ex.pose))
    assert vals["u1"] == ex.pose.preload[0] and vals["torque.leg1.elbow"] == ex.pose.torque[1]
    assert parse_pose_text(" 0.1 ; -2 ") == (0.1, -2.0)
    with pytest.raises(InputError, match="must be 2 comma-separated numbers, got 3"):
        parse_pose_text("1,2,3")


def test_the_control_quantities_are_offered_and_mapped(app):
    assert {"kdir-range", "lambda-min-range", "lambda-max-range", "anisotropy-range"} <= \
        {v for v, _ in app.w_quantity.options}
    app.w_n.value = "31"
    app.w_quantity.value = "kdir-range"
    assert app.w_direction.visible and error_of(app) == ""
    app.w_direction.value = 30.0
    ws, values, _, _ = vsmlab.analysis.map_quantity(app.mech, (1, 1, 1), "kdir-range", cells=30, direction=30.0)
    np.testing.assert_array_equal(app.map.values, values)
    assert "30 deg" in app.fig_map.title.text
    app.w_quantity.value = "anisotropy-range"
    assert not app.w_direction.visible and app.map.quantity == "anisotropy-range" and error_of(app) == ""


class _Doc:
    """What the page needs of a server document: next-tick callbacks (run by hand here) and hold/unhold."""

    def __init__(self):
        self.callbacks = []

    def add_next_tick_callback(self, cb):
        self.callbacks.append(cb)

    def hold(self, policy):
        pass

    def unhold(self):
        pass


def test_a_slow_map_is_computed_in_the_background_and_only_the_latest_is_shown(monkeypatch):
    import vsmlab.explore._state as state
    monkeypatch.setattr(state, "LIVE_SECONDS", 0.0)  # every control map counts as slow
    doc = _Doc()
    ex = Explorer(ExplorerOptions(design="3R^RR", n=31), doc=doc)
    sv_map = ex.map
    ex.w_quantity.value = "lambda-min-range"   # slow: the certified path, in a thread
    ex.w_quantity.value = "lambda-max-range"   # asked for before the first arrived
    assert ex.map is sv_map and "in the background" in ex.status.text
    for t in [t for t in __import__("threading").enumerate() if t.name == "vsmlab-explore-map"]:
        t.join(60)
    assert len(doc.callbacks) == 2
    for cb in doc.callbacks:
        cb()
    assert ex.map.quantity == "lambda-max-range" and error_of(ex) == ""
    assert "in the background" not in ex.status.text


def test_a_control_map_is_live_when_its_estimate_is_short():
    """A control map whose estimate (the cost model, on the map's grid) is within LIVE_SECONDS is computed at
    once, like sv; the anisotropy of 4R^RR at 101 points across (estimated tens of seconds) and every map under a
    load go to the background."""
    from vsmlab.explore._state import LIVE_SECONDS, is_slow
    from vsmlab.model import design
    small = design("3R^RR")
    for q in ("kdir-range", "lambda-min-range", "lambda-max-range"):
        assert not is_slow(q, None, mech=small, grid="fitted", n=31)
        assert not is_slow(q, None, mech=small, grid="paper", n=31)
        assert is_slow(q, (0.0, -5.0), mech=small, n=31)
        assert is_slow(q, None)  # no mechanism to estimate for
    assert not is_slow("sv", None) and is_slow("sv", (1.0, 0.0))
    assert is_slow("anisotropy-range", None, mech=design("4R^RR"), n=101)
    doc = _Doc()
    ex = Explorer(ExplorerOptions(design="3R^RR", n=31), doc=doc)
    ex.w_quantity.value = "lambda-max-range"
    assert ex.map.quantity == "lambda-max-range" and not doc.callbacks
    assert "in the background" not in ex.status.text and LIVE_SECONDS >= 1.0


def test_round_off_in_k_x_is_shown_as_zero_and_the_menus_fit():
    from vsmlab.explore._app import number_cell
    shown = lambda cell: re.search(r">([^<]*)</td>", cell).group(1)  # noqa: E731
    assert shown(number_cell("K_xy", -3.5527e-15, 5, scale=250.0)) == "0"  # round-off of entries of 250
    assert 'data-value="-3.5527e-15"' in number_cell("K_xy", -3.5527e-15, 5, scale=250.0)  # exact value kept
    assert shown(number_cell("K_xy", -3.5527e-3, 5, scale=250.0)) == "-0.0035527"  # a real entry stays
    assert shown(number_cell("K_xy", -3.5527e-15, 5)) == "-3.5527e-15"  # not a matrix entry: as it is
    ex = Explorer(ExplorerOptions(design="4R^RR", geometry=(0.4, 0.4, 0.5)))
    ex.set_pose(0.0, 0.0)  # on the symmetry axes: K_xy vanishes up to round-off
    text = ex.numbers.text
    for tag in ("K", "K_min", "K_max"):
        cell = re.search(rf'<td class="num" data-key="{tag}_xy"[^>]*>([^<]*)</td>', text).group(1)
        assert "e-1" not in cell, (tag, cell)
    assert all(len(label) <= 15 for _, label in ex.w_grid.options)  # "fitted to workspa..." was cut
    assert "base-circle diameters" in ex.roots[0].select_one({"name": "map"}).yaxis[0].axis_label


def test_a_slow_map_shows_a_certified_preview_first(monkeypatch):
    """A background map of 41 points across or more first shows one at a quarter of its points across (the same
    quantity, certified at its own points, as the map command computes it), then the map itself."""
    import vsmlab.explore._state as state
    from vsmlab.explore._state import PREVIEW_MIN_N, compute_map, preview_points
    monkeypatch.setattr(state, "LIVE_SECONDS", 0.0)  # every control map counts as slow
    assert preview_points(PREVIEW_MIN_N - 1) is None and preview_points(101) == 25
    doc = _Doc()
    ex = Explorer(ExplorerOptions(design="3R^RR", n=44), doc=doc)
    ex.w_quantity.value = "lambda-max-range"
    assert "a preview at 11 points across first" in ex.status.text
    for t in [t for t in __import__("threading").enumerate() if t.name == "vsmlab-explore-map"]:
        t.join(60)
    assert len(doc.callbacks) == 2  # the preview, then the map
    doc.callbacks[0]()
    preview = compute_map(ex.mech, ex.solution, "lambda-max-range", n=11)
    assert ex.map.quantity == "lambda-max-range" and ex.map.values.shape == preview.values.shape
    np.testing.assert_array_equal(ex.map.values, preview.values)
    assert "a preview of lambda-max-range at 11 points across" in ex.status.text and error_of(ex) == ""
    doc.callbacks[1]()
    assert ex.map.values.shape == compute_map(ex.mech, ex.solution, "lambda-max-range", n=44).values.shape
    assert "preview" not in ex.status.text and "in the background" not in ex.status.text


def test_a_preview_asked_for_no_longer_is_not_shown_and_its_map_not_computed(monkeypatch):
    import vsmlab.explore._state as state
    monkeypatch.setattr(state, "LIVE_SECONDS", 0.0)
    doc = _Doc()
    ex = Explorer(ExplorerOptions(design="3R^RR", n=44), doc=doc)
    sv_map = ex.map
    gate = __import__("threading").Event()
    real = state.compute_map

    def held(*args, **kwargs):  # the first request's preview waits until the second request was made
        if args[2] == "lambda-min-range":
            gate.wait(60)
        return real(*args, **kwargs)
    monkeypatch.setattr(sys.modules["vsmlab.explore._app"], "compute_map", held)
    ex.w_quantity.value = "lambda-min-range"
    ex.w_quantity.value = "lambda-max-range"
    gate.set()
    for t in [t for t in __import__("threading").enumerate() if t.name == "vsmlab-explore-map"]:
        t.join(60)
    assert len(doc.callbacks) == 3  # the stale preview (dropped when run) and the latest preview and map
    for cb in doc.callbacks:
        cb()
    assert ex.map is not sv_map and ex.map.quantity == "lambda-max-range" and error_of(ex) == ""


@pytest.mark.parametrize("quantity", ["sv", "anisotropy-range"])
def test_the_map_colours_follow_the_map_commands_robust_scale(quantity):
    """The page's colour scale is vsmlab map's (vsmlab._shared.robust_limits): the 1st-99th percentile where a few
    points stretch the range (the anisotropy near the workspace's edge), said in the colour bar's title."""
    from vsmlab._shared import robust_limits
    ex = Explorer(ExplorerOptions(design="4R^RR", n=31, quantity=quantity))
    assert ex.map.quantity == quantity and error_of(ex) == ""
    lo, hi, _, clipped = robust_limits(ex.map.finite)
    assert (ex.mapper.low, ex.mapper.high) == (lo, hi)
    assert ("(1st-99th percentile)" in ex.colorbar.title) == clipped
    if quantity == "anisotropy-range":
        assert clipped and hi < float(np.max(ex.map.finite))  # its tail is clipped
