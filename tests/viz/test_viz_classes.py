"""Maps draw the points without a finite value in the colour of their class, with a counting legend (issue 21)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402

import vsmlab  # noqa: E402
from vsmlab.analysis import map_quantity  # noqa: E402
from vsmlab.viz import plot_map  # noqa: E402
from vsmlab.viz._maps import CLASS_COLOURS  # noqa: E402


def test_each_class_is_its_own_layer_with_its_count():
    mech = vsmlab.design("R^2RR+R^RR", r=0.4, l=0.4)
    ws, values, label, rng = map_quantity(mech, (1, 1), "sv", 41, load=(20.0, 0.0), geometric=True)
    classes = rng.point_class
    counts = np.bincount(classes, minlength=4)
    assert counts[1] and counts[2] and counts[3]  # the case has every class
    fig = plot_map(ws, values, label=label, classes=classes)
    ax = fig.axes[0]
    layers = [im for im in ax.images if im.get_cmap().N == 1]
    colours = {matplotlib.colors.to_hex(im.get_cmap()(0.5)) for im in layers}
    assert {CLASS_COLOURS[c][0] for c in (1, 2, 3)} <= colours
    texts = [t.get_text() for t in fig.legends[0].get_texts()]
    for code in (1, 2, 3):
        assert any(t.startswith(CLASS_COLOURS[code][1]) and f"({counts[code]:,})" in t for t in texts), texts
    # a class layer covers exactly its points
    for im in layers:
        hex_ = matplotlib.colors.to_hex(im.get_cmap()(0.5))
        code = next((c for c, (col, _) in CLASS_COLOURS.items() if col == hex_), None)
        if code is not None:
            assert int(np.sum(~np.ma.getmaskarray(im.get_array()))) == counts[code]


def test_no_colour_bar_without_a_finite_value():
    mech = vsmlab.design("4R^RR", r=0.4, l=0.4)
    ws, values, label, rng = map_quantity(mech, (1, 1, 1, 1), "sv", 21, load=(5.0, 0.0), geometric=True)
    assert not np.any(np.isfinite(values))
    fig = plot_map(ws, values, label=label, classes=rng.point_class)
    assert len(fig.axes) == 1  # no colour bar axes: no dummy 0-1 scale
