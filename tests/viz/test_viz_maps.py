"""Tests of vsmlab.viz._maps: heat maps of a workspace, stiffness ellipses, map titles and map_figure."""

import numpy as np
import pytest
from matplotlib.collections import EllipseCollection
from matplotlib.figure import Figure

from vsmlab.analysis import map_quantity, stiffness_range, workspace, wssm
from vsmlab.errors import InputError, OptionError
from vsmlab.model import design
from vsmlab.viz import map_figure, map_title, plot_map
from vsmlab.viz._maps import ELLIPSE_CAP, ELLIPSE_FILL, ELLIPSE_PERCENTILE

RES = 41


@pytest.fixture(scope="module")
def mapped():
    """3R^RR, geometry B, solution (1, 2, 1): the sv map and the independent wssm result."""
    mech = design("3R^RR", r=0.4, l=0.4, e=0.5)
    sol = (1, 2, 1)
    return mech, sol, map_quantity(mech, sol, "sv", RES), wssm(mech, sol, resolution=RES)


def test_plot_map_draws_values_on_the_grid(mapped):
    mech, sol, (ws, values, label, _), _ = mapped
    fig = plot_map(ws, values, label=label, title="t")
    assert isinstance(fig, Figure)
    ax = fig.axes[0]
    im = ax.images[0]
    data = np.ma.filled(im.get_array().astype(float), np.nan)
    np.testing.assert_array_equal(np.isnan(data), ~ws.mask | ~np.isfinite(ws.to_grid(values)))
    np.testing.assert_allclose(data[ws.mask], values, rtol=1e-12)
    # pixel centres sit on the grid points: extent is half a cell beyond the first and last points
    dx = ws.xs[1] - ws.xs[0]
    dy = ws.ys[1] - ws.ys[0]
    np.testing.assert_allclose(im.get_extent(), [ws.xs[0] - dx / 2, ws.xs[-1] + dx / 2,
                                                 ws.ys[0] - dy / 2, ws.ys[-1] + dy / 2])
    assert im.origin == "lower"
    assert ax.get_aspect() == 1.0
    # the colour bar carries the label; the bases are drawn where they are
    assert len(fig.axes) == 2 and fig.axes[1].get_ylabel() == label
    base_lines = [ln for ln in ax.lines if ln.get_marker() == "o" and len(ln.get_xdata()) == mech.n_legs]
    np.testing.assert_allclose(np.column_stack(base_lines[0].get_data()), mech.bases)
    # the outline follows the mask: every contour vertex lies between a kept and a dropped grid point
    verts = np.concatenate([p.vertices for c in ax.collections if hasattr(c, "get_paths") and
                            not isinstance(c, EllipseCollection) for p in c.get_paths()])
    ix = np.clip(np.round((verts[:, 0] - ws.xs[0]) / dx - 0.5).astype(int), -1, ws.resolution - 1)
    iy = np.clip(np.round((verts[:, 1] - ws.ys[0]) / dy).astype(int), 0, ws.resolution - 1)
    pad = np.pad(ws.mask, 1)
    near = pad[iy + 1, ix + 1] | pad[iy + 1, ix + 2]
    far = ~pad[iy + 1, ix + 1] | ~pad[iy + 1, ix + 2]
    horizontal = np.isclose(((verts[:, 0] - ws.xs[0]) / dx) % 1, 0.5)
    assert np.all((near & far)[horizontal])


def test_plot_map_constant_values_get_a_readable_scale():
    # a VIA-only design: sv is ln((3 pi^2 - 5) / 5) everywhere, up to round-off
    ws, values, label, _ = map_quantity(design("R^2RR+R^RR"), (1, 1), "sv", RES)
    assert np.ptp(values) < 1e-9
    fig = plot_map(ws, values, label=label)
    lo, hi = fig.axes[0].images[0].get_clim()
    assert lo < values.min() and hi > values.max() and hi - lo >= 1e-3
    assert fig.axes[1].yaxis.get_major_formatter().get_useOffset() is False


def test_plot_map_rejects_misaligned_values(mapped):
    _, _, (ws, values, label, rng), _ = mapped
    with pytest.raises(InputError, match="one per workspace point"):
        plot_map(ws, values[:-1], label=label)
    other = workspace(design("3R^RR", r=0.4, l=0.4, e=0.5), (1, 2, 1), RES - 10)
    with pytest.raises(InputError, match="workspace points"):
        plot_map(ws, values, label=label, ellipses=stiffness_range(other.config))
    with pytest.raises(InputError, match="Workspace"):
        plot_map(ws.points, values, label=label)


def test_plot_map_into_given_axes(mapped):
    _, _, (ws, values, label, _), _ = mapped
    fig = Figure()
    ax = fig.add_subplot()
    assert plot_map(ws, values, label=label, ax=ax, colorbar=False, legend=False) is fig
    assert len(fig.axes) == 1 and ax.get_legend() is None


def _ellipse_data(c, index, ext):
    offs = c.get_offsets()
    w = c.get_widths() if hasattr(c, "get_widths") else 2 * c._widths
    h = c.get_heights() if hasattr(c, "get_heights") else 2 * c._heights
    ang = np.radians(c.get_angles() if hasattr(c, "get_angles") else c._angles)
    ks = np.array([index[tuple(p)] for p in np.round(offs, 12)])
    return offs, w, h, ang, ks, np.linalg.eigvalsh(ext.K[ks])


@pytest.mark.parametrize("design_id,geometry,sol", [("3R^RR", (0.4, 0.4, 0.5), (1, 2, 1)),
                                                    ("R^R^R+R^RR", (0.5, 0.25, 0.5), (2, 1)),
                                                    ("2R^2RR", (0.5, 0.25, 0.5), (1, 1))])
def test_ellipses_follow_eigen_decomposition(design_id, geometry, sol):
    mech = design(design_id, *geometry)
    ws, values, label, rng = map_quantity(mech, sol, "sv", 51)
    fig = plot_map(ws, values, label=label, ellipses=rng)
    ax = fig.axes[0]
    colls = {c.get_gid(): c for c in ax.collections if isinstance(c, EllipseCollection)}
    assert {"ellipses-min", "ellipses-max"} <= set(colls) <= {"ellipses-min", "ellipses-max",
                                                             "ellipses-min-shrunk", "ellipses-max-shrunk"}
    index = {tuple(p): k for k, p in enumerate(np.round(ws.points, 12))}
    offsets = np.concatenate([c.get_offsets() for c in colls.values()])
    spacing = min(np.min(np.diff(np.unique(offsets[:, 0]))), np.min(np.diff(np.unique(offsets[:, 1]))))
    scales, n = [], {}
    shrunk_s = None
    for gid, c in colls.items():
        ext = rng.minimum if gid.startswith("ellipses-min") else rng.maximum
        offs, w, h, ang, ks, lam = _ellipse_data(c, index, ext)
        n[gid] = len(offs)
        # shape: axis ratio sqrt(lambda_min / lambda_max), major axis along the top eigenvector
        np.testing.assert_allclose(h / w, np.sqrt(lam[:, 0] / lam[:, 1]), rtol=1e-9)
        major = np.stack([np.cos(ang), np.sin(ang)], axis=-1)
        Kv = np.einsum("nij,nj->ni", ext.K[ks], major)
        np.testing.assert_allclose(Kv, lam[:, 1:] * major, rtol=1e-7, atol=1e-7 * lam[:, 1:].max())
        s = w / np.sqrt(lam[:, 1])
        if gid.endswith("shrunk"):  # shrunk exactly to the cap, and only those above it
            np.testing.assert_allclose(w / 2, ELLIPSE_CAP * spacing, rtol=1e-9)
            assert c.get_linestyle()[0][1] is not None  # dashed
            shrunk_s = s
        else:
            assert np.all(w / 2 <= ELLIPSE_CAP * spacing * (1 + 1e-9))
            scales.append(s)
    scale = np.concatenate(scales)
    np.testing.assert_allclose(scale, scale[0], rtol=1e-9)  # one scale for min and max alike
    if shrunk_s is not None:
        assert np.all(shrunk_s < scale[0])
    # the scale puts the ELLIPSE_PERCENTILE of all semi-major axes at ELLIPSE_FILL of the spacing
    all_major = np.concatenate([_ellipse_data(c, index, rng.minimum if g.startswith("ellipses-min")
                                              else rng.maximum)[5][:, 1] for g, c in colls.items()]) ** 0.5
    ref = np.percentile(all_major, ELLIPSE_PERCENTILE)
    assert scale[0] / 2 * ref == pytest.approx(ELLIPSE_FILL * spacing, rel=1e-9)
    assert n["ellipses-min"] + n.get("ellipses-min-shrunk", 0) == n["ellipses-max"] + n.get("ellipses-max-shrunk", 0)
    assert 12 <= n["ellipses-max"] + n.get("ellipses-max-shrunk", 0) <= 12 * 12


def test_ellipses_must_be_a_stiffness_range(mapped):
    _, _, (ws, values, label, _), _ = mapped
    with pytest.raises(InputError, match="StiffnessRange"):
        plot_map(ws, values, label=label, ellipses="yes")


def test_map_title(mapped):
    mech, sol, (ws, values, _, _), ref = mapped
    assert map_title(mech, sol, "sv", values) == (f"3R^RR: r=0.4, l=0.4, e=0.5, solution 1-2-1\n"
                                                  f"wssm = mean sv = {ref.wssm:.3f}")
    assert map_title(mech, sol, " Condition ", values) == "3R^RR: r=0.4, l=0.4, e=0.5, solution 1-2-1"
    with pytest.raises(OptionError, match="allowed: lndet-min"):
        map_title(mech, sol, "volume", values)


def test_map_figure_is_map_quantity_drawn_by_plot_map(mapped):
    mech, sol, (ws, values, label, _), _ = mapped
    fig = map_figure(mech, sol, "sv", resolution=RES, ellipses=True)
    ax = fig.axes[0]
    np.testing.assert_allclose(np.ma.filled(ax.images[0].get_array().astype(float), np.nan)[ws.mask], values)
    assert ax.get_title() == map_title(mech, sol, "sv", values, ws=ws)
    assert ax.get_title().endswith(", paper grid N=41")
    assert fig.axes[1].get_ylabel() == label
    assert any(isinstance(c, EllipseCollection) for c in ax.collections)
    assert map_figure(mech, sol, "condition", resolution=21, title="mine").axes[0].get_title() == "mine"


# -- issue 13: fitted grid, units, singular curve, ellipse scale -------------------------------------------------
def test_map_axes_name_their_unit():
    ws, values, label, _ = map_quantity(design("3R^RR"), (1, 1, 1), "sv", 21)
    ax = plot_map(ws, values, label=label).axes[0]
    assert ax.get_xlabel() == "x (base-circle diameters)" and ax.get_ylabel() == "y (base-circle diameters)"
    # bases on a circle of radius 0.4: the lengths are not base-circle diameters, and the label says so
    ws, values, label, _ = map_quantity(design("3R^RR", r=0.3, l=0.3, e=0.4), (1, 1, 1), "sv", 21)
    ax = plot_map(ws, values, label=label).axes[0]
    assert ax.get_xlabel() == "x (dimensionless; base circle diameter 0.8)"


def _outline_polygons(ax):
    contours = [c for c in ax.collections if type(c).__name__ in ("QuadContourSet", "ContourSet")]
    assert len(contours) == 1
    return sum(int(np.sum(p.codes == 1)) if p.codes is not None else 1 for p in contours[0].get_paths())


def test_singular_curve_is_one_grey_line_not_outlined_holes():
    from vsmlab.viz._maps import SINGULAR_COLOUR
    mech = design("R^2RR+R^RR")
    ws, values, label, _ = map_quantity(mech, (1, 1), "sv", cells=120)
    assert ws.filtered.sum() > 20  # the singular curve crosses the workspace
    fig = plot_map(ws, values, label=label)
    ax = fig.axes[0]
    assert _outline_polygons(ax) == 1  # one outline, no ring around every dropped point
    grey = ax.images[1]
    layer = ~np.ma.getmaskarray(grey.get_array())
    assert np.all(ws.filtered[layer]) and layer.sum() >= 0.9 * ws.filtered.sum()
    assert grey.get_extent() == ax.images[0].get_extent()
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "singular (condition index < 1e-4)" in labels
    entry = fig.legends[0].legend_handles[labels.index("singular (condition index < 1e-4)")]
    assert entry.get_color() == SINGULAR_COLOUR
    # a design without a singular curve inside gets no such entry
    ws, values, label, _ = map_quantity(design("2R^R^R"), (1, 1), "sv", cells=80)
    fig = plot_map(ws, values, label=label)
    assert len(fig.axes[0].images) == 1
    assert not any("singular" in t.get_text() for t in fig.legends[0].get_texts())


def test_ellipses_have_a_scale_and_visible_minimum_ellipses():
    from vsmlab.viz._maps import ELLIPSE_MIN_COLOUR
    mech = design("4R^RR")
    ws, values, label, rng = map_quantity(mech, (1, 1, 1, 1), "sv", cells=80)
    fig = plot_map(ws, values, label=label, ellipses=rng)
    ax = fig.axes[0]
    colls = {c.get_gid(): c for c in ax.collections if isinstance(c, EllipseCollection)}
    # white minimum ellipses carry a dark outline, so they show on yellow too
    from matplotlib.colors import to_rgb
    from matplotlib.patheffects import withStroke
    (stroke,) = colls["ellipses-min"].get_path_effects()
    assert isinstance(stroke, withStroke) and max(to_rgb(stroke._gc["foreground"])) <= 0.2
    assert stroke._gc["linewidth"] > colls["ellipses-min"].get_linewidth()[0]
    assert to_rgb(colls["ellipses-min"].get_edgecolor()[0]) == to_rgb(ELLIPSE_MIN_COLOUR)
    # the scale circle: the ellipse of K_x = k I on the scale of the others
    circle = [p for p in ax.patches if p.get_gid() == "ellipse-scale"]
    assert len(circle) == 1
    k_text = [t.get_text() for t in ax.texts if t.get_gid() == "ellipse-scale-label"]
    assert len(k_text) == 1 and k_text[0].startswith("$k$ = ")
    k = float(k_text[0].split("= ")[1])
    mantissa = k / 10 ** np.floor(np.log10(k))
    assert min(abs(mantissa - m) for m in (1, 2, 5)) < 1e-9  # a round number
    c = colls["ellipses-max"]
    index = {tuple(p): i for i, p in enumerate(np.round(ws.points, 12))}
    ks = np.array([index[tuple(p)] for p in np.round(c.get_offsets(), 12)])
    lam = np.linalg.eigvalsh(rng.maximum.K[ks])[:, 1]
    w = c.get_widths() if hasattr(c, "get_widths") else 2 * c._widths
    scale = w / 2 / np.sqrt(lam)
    assert circle[0].get_radius() == pytest.approx(scale[0] * np.sqrt(k), rel=1e-9)
    # inside the view, clear of the workspace
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    cx, cy = circle[0].center
    rad = circle[0].get_radius()
    assert x0 < cx - rad and cx + rad < x1 and y0 < cy - rad and cy + rad < y1
    assert np.min(np.linalg.norm(ws.points - [cx, cy], axis=1)) > rad
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert f"scale: ellipse of $K_x$ = {k:g} $I$" in labels


def test_map_title_names_the_grid():
    mech = design("3R^RR")
    ws, values, _, _ = map_quantity(mech, (1, 1, 1), "sv", cells=50)
    title = map_title(mech, (1, 1, 1), "sv", values, ws=ws)
    assert title.endswith(f"\nmean sv = {np.mean(values):.3f}, fitted grid, cell side {ws.cell_size:.3g}")
    assert "wssm" not in title  # wssm is the paper grid's metric
    paper, pvalues, _, _ = map_quantity(mech, (1, 1, 1), "sv", 41)
    assert map_title(mech, (1, 1, 1), "sv", pvalues, ws=paper).endswith(
        f"\nwssm = mean sv = {np.mean(pvalues):.3f}, paper grid N=41")
    assert map_title(mech, (1, 1, 1), "condition", values, ws=ws).endswith(
        f"\nfitted grid, cell side {ws.cell_size:.3g}")


def test_map_figure_defaults_to_the_fitted_grid():
    mech = design("3R^RR")
    fig = map_figure(mech, (1, 1, 1), "condition", cells=40)
    ax = fig.axes[0]
    assert "fitted grid" in ax.get_title()
    assert max(ax.images[0].get_array().shape) == 41
    assert len(fig.legends) == 1 and ax.get_legend() is None  # below the axes of a new figure


def test_a_few_outliers_do_not_stretch_the_colour_scale(mapped):
    mech, sol, (ws, values, label, _), _ = mapped
    spiked = np.array(values, dtype=float)
    spiked[0] = values.max() + 10 * np.ptp(values)  # one near-singular point, far stiffer (of 85)
    fig = plot_map(ws, spiked, label=label)
    lo, hi = fig.axes[0].images[0].get_clim()
    np.testing.assert_allclose([lo, hi], np.percentile(spiked, [1, 99]))
    bar = fig.axes[1]
    assert "clipped to the 1st-99th percentile" in bar.get_ylabel()
    assert fig.axes[0].images[0].colorbar.extend in ("max", "both")
    # an ordinary map is not clipped; robust=False and given limits keep the full range
    plain = plot_map(ws, values, label=label)
    assert plain.axes[0].images[0].get_clim() == (values.min(), values.max())
    assert plain.axes[1].get_ylabel() == label and plain.axes[0].images[0].colorbar.extend == "neither"
    off = plot_map(ws, spiked, label=label, robust=False)
    assert off.axes[0].images[0].get_clim() == (spiked.min(), spiked.max())
    given = plot_map(ws, spiked, label=label, vmin=0.0, vmax=1.0)
    assert given.axes[0].images[0].get_clim() == (0.0, 1.0)


def test_mechanism_files_and_designs_share_the_axis_label(examples_dir):
    from vsmlab.io import load_mechanism
    for path in sorted(examples_dir.glob("*.toml")):
        if "[[legs]]" not in path.read_text():  # not a mechanism file (e.g. a synthesis problem)
            continue
        mech = load_mechanism(path)
        if mech.platform is not None or mech.n_legs < 2:
            continue
        from vsmlab.viz._labels import base_circle, length_label
        label = length_label("x", mech)
        if f"{2 * base_circle(mech)[1]:.3g}" == "1":
            assert label == "x (base-circle diameters)", path.name
        else:
            assert "dimensionless; base circle diameter" in label and "diameter 1)" not in label, path.name
