"""Figures of platform mechanisms (issue 15): the schematic shows the platform; the orientation map."""

import math

import numpy as np
import pytest

import vsmlab
from vsmlab.analysis import map_quantity, orientation_map, workspace
from vsmlab.errors import InputError
from vsmlab.viz import draw_mechanism, plot_map, plot_orientation_map, singular_splits
from vsmlab.viz._orientation_maps import SPLIT_COLOUR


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


def _split_by_brute_force(mech, om):
    """Points with a gap of reached-but-ill-conditioned samples between two valid ones, found sample by sample
    from the constant-orientation workspaces with and without the condition filter."""
    n = om.xs.size
    valid = np.stack([workspace(mech, om.solution, n, orientation=float(p)).mask for p in om.phis], axis=-1)
    reached = np.stack([workspace(mech, om.solution, n, orientation=float(p), condition_cutoff=0.0).mask
                        for p in om.phis], axis=-1)
    S = om.phis.size
    out = np.zeros((n, n), dtype=bool)
    for iy, ix in zip(*np.nonzero(valid.any(axis=-1) & ~valid.all(axis=-1))):
        v, r = valid[iy, ix], reached[iy, ix]
        start = int(np.argmax(v))  # a valid sample: walk once round the circle from it
        gap = []
        for k in range(1, S + 1):
            j = (start + k) % S
            if v[j]:
                out[iy, ix] |= bool(gap) and all(r[g] for g in gap)
                gap = []
            else:
                gap.append(j)
    return out


@pytest.mark.parametrize("r, l, resolution, samples", [(0.5, 0.25, 41, 180), (0.4, 0.4, 51, 120)])
def test_singular_splits_are_the_gaps_of_ill_conditioned_samples(r, l, resolution, samples):
    """Geometry A: ranges split in two runs; geometry B also full turns but for one singular sample (one run)."""
    mech = vsmlab.design("4R^RR", r=r, l=l, e=0.5, platform=0.1)
    om = orientation_map(mech, resolution=resolution, samples=samples)
    split = singular_splits(om)
    assert split.sum() >= 3  # the singular orientations along the symmetry lines
    np.testing.assert_array_equal(split, _split_by_brute_force(mech, om))
    if r == 0.4:
        assert np.sum(om.count[split] == samples - 1) >= 2  # one run, closed by one singular sample
    assert not np.any(split & om.full) and np.all(om.reachable[split])
    # a map computed with another cut-off: its counts disagree with the default filter, nothing is marked
    loose = orientation_map(mech, resolution=resolution, samples=samples, condition_cutoff=0.0)
    assert not singular_splits(loose).any()
    with pytest.raises(InputError, match="OrientationMap"):
        singular_splits(om.count)


def test_the_orientation_map_draws_the_splits_as_a_class():
    om = orientation_map(vsmlab.design("4R^RR", r=0.5, l=0.25, e=0.5, platform=0.1), resolution=41, samples=180)
    n_split = int(singular_splits(om).sum())
    fig = plot_orientation_map(om)
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert f"a near-singular orientation splits the range ({n_split} points)" in labels
    for ax in fig.axes[:2]:  # the two panels (the colour bars follow)
        layers = [im for im in ax.get_images() if getattr(im.get_cmap(), "colors", None) == [SPLIT_COLOUR]]
        assert len(layers) == 1 and int(layers[0].get_array().count()) == n_split
    assert "N=41 (cell side 0.0675)" in fig.get_suptitle()  # 2 (e + r + l + a) / 40
