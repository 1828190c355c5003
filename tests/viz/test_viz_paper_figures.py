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
