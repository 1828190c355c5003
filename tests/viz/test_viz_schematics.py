"""Tests of vsmlab.viz._schematics: mechanism schematics and the paper's Figures 1 and 3."""

import math
import subprocess
import sys

import numpy as np
import pytest
from matplotlib.figure import Figure
from matplotlib.patches import FancyArrowPatch

from vsmlab.analysis import configure, leg_forward_kinematics, well_conditioned_pose
from vsmlab.errors import InputError, UnreachablePoseError
from vsmlab.model import DESIGN_IDS, DESIGNS, SEA, VIA, design, symmetric_bases
from vsmlab.viz import base_geometry_figure, design_overview, draw_mechanism


def _arrows(ax):
    return [p for p in ax.patches if isinstance(p, FancyArrowPatch)]


@pytest.mark.parametrize("design_id", DESIGN_IDS)
def test_draw_mechanism_marks_sea_and_via_at_their_joints(design_id):
    mech = design(design_id)
    sol = tuple([2] + [1] * (mech.n_legs - 1))
    x = well_conditioned_pose(mech, sol)
    fig = draw_mechanism(mech, sol, x=x)
    ax = fig.axes[0]
    cfg = configure(mech, x[None], sol)
    _, elbows = leg_forward_kinematics(mech.bases, mech.r, mech.l, cfg.theta[0], cfg.phi[0])
    want = {}
    for i, leg in enumerate(mech.legs):
        for pos, joint in ((mech.bases[i], leg.base_joint), (elbows[i], leg.elbow_joint)):
            if isinstance(joint, (SEA, VIA)):
                want[tuple(np.round(pos, 9))] = "sea" if isinstance(joint, SEA) else "via"
    got = {}
    for p in _arrows(ax):
        v = p._path_original.vertices  # the arc as given, in data coordinates (get_path adds the head)
        centre = min(want, key=lambda c: np.ptp(np.linalg.norm(v - np.array(c), axis=1)))
        d = np.linalg.norm(v - np.array(centre), axis=1)
        assert np.ptp(d) < 1e-7 * d.mean(), "an arrow that is not an arc around a joint"
        got.setdefault(centre, []).append(p.get_gid())
    assert set(got) == set(want)
    for c, kind in want.items():
        assert got[c] == [f"{kind}-arrow"] * (1 if kind == "sea" else 2)
    n_sea = sum(isinstance(j, SEA) for leg in mech.legs for j in leg.joints)
    n_via = sum(isinstance(j, VIA) for leg in mech.legs for j in leg.joints)
    assert len(_arrows(ax)) == n_sea + 2 * n_via
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "SEA (single arrow)" in labels and "VIA (double arrow)" in labels
    assert ax.get_aspect() == 1.0
    # links: each leg's polyline goes base -> elbow -> end-effector
    legs = [np.column_stack(ln.get_data()) for ln in ax.lines if len(ln.get_xdata()) == 3]
    for i in range(mech.n_legs):
        assert any(np.allclose(p, [mech.bases[i], elbows[i], x]) for p in legs)


def test_draw_mechanism_default_pose_and_title():
    mech = design("3R^RR")
    fig = draw_mechanism(mech)
    x = well_conditioned_pose(mech)
    ee = [p for p in fig.axes[0].patches if hasattr(p, "get_radius") and p.get_facecolor()[:3] != (1, 1, 1)]
    assert any(np.allclose(p.center, x) for p in ee)
    assert fig.axes[0].get_title() == (f"3R^RR ({DESIGNS['3R^RR'].latex})\nr=0.5, l=0.25, e=0.5, solution "
                                       f"1-1-1, x = ({x[0]:.3g}, {x[1]:.3g})")


@pytest.mark.parametrize("x", [(3.0, 0.0), (0.0, 0.0)])
def test_draw_mechanism_unreachable_pose(x):
    # geometry A: 2-leg bases at (+-0.5, 0), reach [0.25, 0.75]; (0, 0) is reachable, (3, 0) is not
    mech = design("2R^R^R")
    if x == (0.0, 0.0):
        assert isinstance(draw_mechanism(mech, x=x), Figure)
    else:
        with pytest.raises(UnreachablePoseError, match="outside the workspace"):
            draw_mechanism(mech, x=x)


def test_draw_mechanism_rejects_bad_input():
    with pytest.raises(InputError, match="Mechanism"):
        draw_mechanism("2R^R^R")
    with pytest.raises(InputError, match="one pose"):
        draw_mechanism(design("2R^R^R"), x=[[0.0, 0.0], [0.1, 0.1]])


def test_design_overview_has_all_six_grouped():
    fig = design_overview()
    axes = [ax for sf in fig.subfigs for ax in sf.axes]
    titles = [ax.get_title() for ax in axes]
    assert len(axes) == 6
    for d in DESIGN_IDS:
        assert sum(t.startswith(d + " ") for t in titles) == 1
    groups = [sf._suptitle.get_text() for sf in fig.subfigs]
    assert groups == ["VIA in the base", "activated passive joints", "additional legs"]
    for sf, group in zip(fig.subfigs, groups):
        for ax in sf.axes:
            assert DESIGNS[ax.get_title().split()[0]].group == group
    assert len(fig.legends) == 1


def test_base_geometry_figure_places_bases_on_the_circle():
    e = 0.7
    fig = base_geometry_figure(e=e)
    assert len(fig.axes) == 3
    for ax, n in zip(fig.axes, (2, 3, 4)):
        dots = [ln for ln in ax.lines if len(ln.get_xdata()) == n and ln.get_marker() == "o"]
        np.testing.assert_allclose(np.column_stack(dots[0].get_data()), symmetric_bases(n, e))
        circles = [p for p in ax.patches if hasattr(p, "get_radius")]
        assert any(math.isclose(c.get_radius(), e) and np.allclose(c.center, 0) for c in circles)
        texts = {t.get_text() for t in ax.texts}
        assert {"$e$", "$r$", "$l$", "$x$", "$y$", "$O$"} <= texts


def test_import_keeps_the_users_backend():
    code = ("import matplotlib, sys; matplotlib.use('svg'); import vsmlab.viz as P; "
            "from vsmlab.model import design; P.draw_mechanism(design('2R^2RR')); "
            "print(matplotlib.get_backend(), 'matplotlib.pyplot' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["svg", "False"]


def _overlaps(fig, axes):
    """Pairs (i, j) of axes whose title's box overlaps the title or the axes box of the other."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    FigureCanvasAgg(fig).draw()
    renderer = fig.canvas.get_renderer()
    titles = [ax.title.get_window_extent(renderer) for ax in axes]
    boxes = [ax.get_window_extent(renderer) for ax in axes]
    return [(i, j) for i in range(len(axes)) for j in range(len(axes))
            if i != j and (titles[i].overlaps(titles[j]) or titles[i].overlaps(boxes[j]))]


@pytest.mark.parametrize("layout", ["constrained", None])
def test_titles_in_a_grid_of_axes_keep_out_of_their_neighbours(layout):
    fig = Figure(figsize=(7.0, 4.5), layout=layout)
    axes = fig.subplots(2, 3).ravel()
    for ax, d in zip(axes, DESIGN_IDS):
        draw_mechanism(design(d), ax=ax, legend=False)
    if layout is None:  # no layout engine: only the titles side by side can collide
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        FigureCanvasAgg(fig).draw()
        r = fig.canvas.get_renderer()
        titles = [ax.title.get_window_extent(r) for ax in axes]
        assert not [(i, j) for i in range(6) for j in range(i + 1, 6) if titles[i].overlaps(titles[j])]
    else:
        assert _overlaps(fig, list(axes)) == []
    # wrapped after commas, never inside the pose's parentheses, and nothing lost
    for ax, d in zip(axes, DESIGN_IDS):
        text = ax.get_title()
        assert text.startswith(d) and "x = (" in text
        assert all(line.count("(") == line.count(")") for line in text.split("\n"))
        assert ax.title.get_fontsize() >= 7


def test_title_of_a_new_figure_is_not_rewrapped():
    fig = draw_mechanism(design("3R^RR"), title="a, b, c")
    assert fig.axes[0].get_title() == "a, b, c" and fig.axes[0].title.get_fontsize() == 10


def test_hat_of_a_via_sits_on_the_r():
    fig = design_overview()
    titles = {ax.get_title().split()[0]: ax.get_title() for sf in fig.subfigs for ax in sf.axes}
    for d in ("R^2RR+R^RR", "2R^2RR"):
        assert r"\hat{R}{}^2" in titles[d] and r"\hat{R}^2" not in titles[d]
    from vsmlab.viz._labels import display_name
    assert display_name(design("2R^2RR")) == r"2R^2RR ($2\hat{R}{}^2RR$)"


def test_base_geometry_figure_draws_the_given_leg():
    r, l, e = 0.3, 0.3, 0.4
    fig = base_geometry_figure(e=e, r=r, l=l)
    assert "sketched leg: r = 0.3, l = 0.3" in fig._suptitle.get_text()
    for ax in fig.axes:
        (leg,) = [ln for ln in ax.lines if len(ln.get_xdata()) == 3 and ln.get_color() == "tab:green"]
        pts = np.column_stack(leg.get_data())
        np.testing.assert_allclose(np.linalg.norm(np.diff(pts, axis=0), axis=1), [r, l])
        lo, hi = ax.get_xlim()
        assert np.all((pts > lo) & (pts < hi))  # the whole leg is in view


def test_overview_base_labels_print_large_and_clear_of_the_ground():
    """The report prints the overview at 7.5 / 10.5 of its size: its base labels must be at least 7 pt there,
    and no label may sit on a ground symbol (bar, hatching, triangle) or on another label."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.patches import Polygon as MplPolygon

    from vsmlab.report._build import PRINT_WIDTHS
    from vsmlab.viz._schematics import OVERVIEW_LABEL_SIZE
    fig = design_overview()
    FigureCanvasAgg(fig).draw()
    renderer = fig.canvas.get_renderer()
    n_labels = 0
    for sf in fig.subfigs:
        for ax in sf.axes:
            labels = [t for t in ax.texts if t.get_text().startswith("$B_")]
            n_labels += len(labels)
            assert all(t.get_fontsize() * 7.5 / PRINT_WIDTHS["design_overview.png"] >= 7 for t in labels)
            assert all(t.get_fontsize() == OVERVIEW_LABEL_SIZE for t in labels)
            ground = [ln for ln in ax.lines if len(ln.get_xdata()) == 2 and ln.get_color() == "k"]
            ground += [p for p in ax.patches if isinstance(p, MplPolygon) and p.get_gid() != "platform"]
            assert ground
            boxes = [t.get_window_extent(renderer) for t in labels]
            for i, box in enumerate(boxes):
                assert not any(box.overlaps(g.get_window_extent(renderer)) for g in ground)
                assert not any(box.overlaps(other) for other in boxes[i + 1:])
                assert sf.bbox.contains(box.x0, box.y0) and sf.bbox.contains(box.x1, box.y1)
    assert n_labels == sum(DESIGNS[d].n_legs for d in DESIGN_IDS)
