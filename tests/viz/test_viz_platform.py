"""Figures of platform mechanisms (issue 15): the schematic shows the platform; the orientation map."""

import math

import numpy as np
import pytest

import vsmlab
from vsmlab.analysis import map_quantity, orientation_map
from vsmlab.errors import InputError
from vsmlab.viz import draw_mechanism, plot_map, plot_orientation_map


def test_the_schematic_draws_the_platform():
    mech = vsmlab.design("4R^RR", r=0.4, l=0.4, platform=0.15)
    fig = draw_mechanism(mech, (1, 2, 1, 1), x=(0.05, -0.03, math.radians(11.5)))
    ax = fig.axes[0]
    plat = [p for p in ax.patches if p.get_gid() == "platform"]
    assert len(plat) == 1
    cfg = vsmlab.configure(mech, [[0.05, -0.03, math.radians(11.5)]], (1, 2, 1, 1))
    corners = plat[0].get_xy()[:-1]  # closed polygon: the first point repeated
    assert {tuple(np.round(c, 9)) for c in corners} == {tuple(np.round(c, 9)) for c in cfg.leg_ends[0]}
    assert "platform a = 0.15" in ax.get_title() and "11.5 deg" in ax.get_title()
    assert "platform (arrow: orientation phi)" in [t.get_text() for t in ax.get_legend().get_texts()]
    # the default pose of a platform, and a pose of the wrong size
    assert draw_mechanism(mech).axes
    with pytest.raises(InputError, match=r"\(x, y, phi\)"):
        draw_mechanism(mech, x=(0.0, 0.0))


def test_platform_maps_draw_the_translational_ellipses():
    mech = vsmlab.design("2R^R^R", platform=0.1)
    ws, values, label, rng = map_quantity(mech, (1, 2), "sv", cells=30, orientation=math.radians(10))
    fig = plot_map(ws, values, label=label, ellipses=rng)
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "max $K_x$ ellipse (translation)" in labels


def test_orientation_map_figure():
    om = orientation_map(vsmlab.design("4R^RR", platform=0.1), resolution=31, samples=60)
    fig = plot_orientation_map(om)
    assert len(fig.axes) == 4  # two panels and their colour bars
    assert "Orientation map of 4R^RR" in fig.get_suptitle() and "every 6 deg" in fig.get_suptitle()
    with pytest.raises(InputError, match="OrientationMap"):
        plot_orientation_map("map")
