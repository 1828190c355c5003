"""Tests of vsmlab.viz._paper_figures: the paper's Figure 4."""

import numpy as np

from vsmlab.analysis import wssm
from vsmlab.model import design
from vsmlab.viz import figure4
from vsmlab.viz._paper_figures import FIGURE4_PERCENTILES

RES = 41


def test_figure4_shares_one_colour_scale():
    fig = figure4(resolution=RES)
    img_axes = [ax for ax in fig.axes if ax.images]
    assert len(img_axes) == 2 and len(fig.axes) == 3  # two panels and ONE colour bar
    mech = design("4R^RR", r=0.4, l=0.4, e=0.5)
    ref = wssm(mech, (1, 1, 1, 1), resolution=RES)
    both = np.concatenate([ref.range.minimum.lndet, ref.range.maximum.lndet])
    clims = [ax.images[0].get_clim() for ax in img_axes]
    assert clims[0] == clims[1]
    both = both[np.isfinite(both)]
    np.testing.assert_allclose(clims[0], np.percentile(both, FIGURE4_PERCENTILES))
    assert np.min(both) <= clims[0][0] < clims[0][1] <= np.max(both)
    assert np.mean((both >= clims[0][0]) & (both <= clims[0][1])) >= 0.98
    left = np.ma.filled(img_axes[0].images[0].get_array().astype(float), np.nan)
    right = np.ma.filled(img_axes[1].images[0].get_array().astype(float), np.nan)
    np.testing.assert_allclose(left[ref.workspace.mask], ref.range.minimum.lndet)
    np.testing.assert_allclose(right[ref.workspace.mask], ref.range.maximum.lndet)
    assert "minimised" in img_axes[0].get_title() and "maximised" in img_axes[1].get_title()
    assert fig._suptitle.get_text().endswith(f"solution 1-1-1-1 of 16, paper grid N={RES}")


def test_figure4_defaults_to_the_fitted_grid():
    from vsmlab.analysis import workspace_fitted
    fig = figure4(cells=60)
    ws = workspace_fitted(design("4R^RR", r=0.4, l=0.4, e=0.5), (1, 1, 1, 1), cells=60)
    assert fig._suptitle.get_text().endswith(f" of 16, {ws.grid_text()}")
    img_axes = [ax for ax in fig.axes if ax.images]
    assert img_axes[0].images[0].get_array().shape == ws.mask.shape
    assert len(fig.legends) == 1 and all(ax.get_legend() is None for ax in fig.axes)
    assert img_axes[0].get_xlabel() == "x (base-circle diameters)"


def test_sv_maps_under_a_load_explain_the_singular_curve_in_their_legend():
    # the VIA design's singular curve under a load: points the springs cannot hold (infeasible) and points
    # whose sv falls below the shared scale beside it; the figure's legend names and counts both
    from vsmlab.analysis import map_quantity
    from vsmlab.viz import sv_maps_figure

    ids = ("R^2RR+R^RR", "4R^RR")
    fig, vmin, _ = sv_maps_figure(ids, r=0.5, l=0.25, e=0.5, cells=60, load=(0.0, -5.0))
    texts = [t.get_text() for t in fig.legends[0].get_texts()]
    ws, values, _, rng = map_quantity(design(ids[0], r=0.5, l=0.25, e=0.5), (1, 1), "sv", cells=60, load=(0, -5))
    infeasible = int(np.sum(rng.point_class == 3))
    assert infeasible > 0
    assert f"infeasible: load not held ({infeasible:,})" in texts
    below = [t for t in texts if t.startswith("below the scale, beside a singular curve")]
    assert len(below) == 1 and int(below[0].rsplit("(", 1)[1].rstrip(")").replace(",", "")) > 0
    # the infeasible points are drawn in their class colour, not left blank
    assert len(fig.axes[0].images) > 1
    # without a load: neither entry
    fig0, _, _ = sv_maps_figure(ids, r=0.5, l=0.25, e=0.5, cells=60)
    texts0 = [t.get_text() for t in fig0.legends[0].get_texts()]
    assert not any(t.startswith(("infeasible", "below the scale")) for t in texts0)
    # one y label per row and one x label per column; titles in two lines
    assert fig.axes[0].get_ylabel() and not fig.axes[1].get_ylabel()
    assert fig.axes[0].get_title().count("\n") == 1
