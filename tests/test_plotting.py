"""Tests of vsmlab.plotting: maps, ellipses, schematics, the paper's figures and save_figure."""

import math
import os
import subprocess
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from matplotlib.collections import EllipseCollection
from matplotlib.figure import Figure
from matplotlib.patches import FancyArrowPatch

from vsmlab.viz import _plotting as plotting
from vsmlab.model import DESIGN_IDS, DESIGNS, design
from vsmlab.errors import InputError, OptionError, UnreachablePoseError
from vsmlab.model import SEA, VIA
from vsmlab.analysis import configure, leg_forward_kinematics
from vsmlab.model import symmetric_bases
from vsmlab.analysis import wssm
from vsmlab.analysis import workspace

RES = 41


@pytest.fixture(scope="module")
def mapped():
    """3R^RR, geometry B, solution (1, 2, 1): the sv map and the independent wssm result."""
    mech = design("3R^RR", r=0.4, l=0.4, e=0.5)
    sol = (1, 2, 1)
    return mech, sol, plotting.map_quantity(mech, sol, "sv", RES), wssm(mech, sol, resolution=RES)


@pytest.mark.parametrize("quantity", plotting.QUANTITIES)
def test_map_quantity_matches_library(mapped, quantity):
    mech, sol, _, ref = mapped
    ws, values, label, rng = plotting.map_quantity(mech, sol, quantity, RES)
    expected = {"lndet-min": ref.range.minimum.lndet, "lndet-max": ref.range.maximum.lndet, "sv": ref.sv,
                "condition": ref.workspace.config.condition}[quantity]
    assert values.shape == (ref.points,)
    np.testing.assert_array_equal(ws.points, ref.workspace.points)
    np.testing.assert_allclose(values, expected, rtol=1e-12, atol=1e-12)
    assert label == plotting.QUANTITY_LABELS[quantity]
    np.testing.assert_allclose(rng.sv, ref.sv, rtol=1e-12)
    if quantity == "sv":
        assert np.nanmean(values) == pytest.approx(ref.wssm, rel=1e-12)


@pytest.mark.parametrize("bad", ["lndet", "SV2", "", "det"])
def test_map_quantity_rejects_unknown_quantity(bad):
    with pytest.raises(OptionError, match="allowed: lndet-min, lndet-max, sv, condition"):
        plotting.map_quantity(design("2R^2RR"), (1, 1), bad, RES)


def test_plot_map_draws_values_on_the_grid(mapped):
    mech, sol, (ws, values, label, _), _ = mapped
    fig = plotting.plot_map(ws, values, label=label, title="t")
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
    ws, values, label, _ = plotting.map_quantity(design("R^2RR+R^RR"), (1, 1), "sv", RES)
    assert np.ptp(values) < 1e-9
    fig = plotting.plot_map(ws, values, label=label)
    lo, hi = fig.axes[0].images[0].get_clim()
    assert lo < values.min() and hi > values.max() and hi - lo >= 1e-3
    assert fig.axes[1].yaxis.get_major_formatter().get_useOffset() is False


def test_plot_map_rejects_misaligned_values(mapped):
    _, _, (ws, values, label, rng), _ = mapped
    with pytest.raises(InputError, match="one per workspace point"):
        plotting.plot_map(ws, values[:-1], label=label)
    other = workspace(design("3R^RR", r=0.4, l=0.4, e=0.5), (1, 2, 1), RES - 10)
    from vsmlab.analysis import stiffness_range
    with pytest.raises(InputError, match="workspace points"):
        plotting.plot_map(ws, values, label=label, ellipses=stiffness_range(other.config))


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
    ws, values, label, rng = plotting.map_quantity(mech, sol, "sv", 51)
    fig = plotting.plot_map(ws, values, label=label, ellipses=rng)
    ax = fig.axes[0]
    colls = {c.get_gid(): c for c in ax.collections if isinstance(c, EllipseCollection)}
    assert {"ellipses-min", "ellipses-max"} <= set(colls) <= {"ellipses-min", "ellipses-max",
                                                             "ellipses-min-shrunk", "ellipses-max-shrunk"}
    index = {tuple(p): k for k, p in enumerate(np.round(ws.points, 12))}
    offsets = np.concatenate([c.get_offsets() for c in colls.values()])
    spacing = min(np.min(np.diff(np.unique(offsets[:, 0]))), np.min(np.diff(np.unique(offsets[:, 1]))))
    scales, majors, n = [], [], {}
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
            np.testing.assert_allclose(w / 2, plotting.ELLIPSE_CAP * spacing, rtol=1e-9)
            assert c.get_linestyle()[0][1] is not None  # dashed
        else:
            assert np.all(w / 2 <= plotting.ELLIPSE_CAP * spacing * (1 + 1e-9))
            scales.append(s)
            majors.append(np.sqrt(lam[:, 1]))
        if gid.endswith("shrunk"):
            shrunk_s = s
    scale = np.concatenate(scales)
    np.testing.assert_allclose(scale, scale[0], rtol=1e-9)  # one scale for min and max alike
    if "shrunk_s" in locals():
        assert np.all(shrunk_s < scale[0])
    # the scale puts the ELLIPSE_PERCENTILE of all semi-major axes at ELLIPSE_FILL of the spacing
    all_major = np.concatenate([_ellipse_data(c, index, rng.minimum if g.startswith("ellipses-min")
                                              else rng.maximum)[5][:, 1] for g, c in colls.items()]) ** 0.5
    ref = np.percentile(all_major, plotting.ELLIPSE_PERCENTILE)
    assert scale[0] / 2 * ref == pytest.approx(plotting.ELLIPSE_FILL * spacing, rel=1e-9)
    assert n["ellipses-min"] + n.get("ellipses-min-shrunk", 0) == n["ellipses-max"] + n.get("ellipses-max-shrunk", 0)
    assert 12 <= n["ellipses-max"] + n.get("ellipses-max-shrunk", 0) <= 12 * 12


def test_figure4_shares_one_colour_scale():
    fig = plotting.figure4(resolution=RES)
    img_axes = [ax for ax in fig.axes if ax.images]
    assert len(img_axes) == 2 and len(fig.axes) == 3  # two panels and ONE colour bar
    mech = design("4R^RR", r=0.4, l=0.4, e=0.5)
    ref = wssm(mech, (1, 1, 1, 1), resolution=RES)
    both = np.concatenate([ref.range.minimum.lndet, ref.range.maximum.lndet])
    clims = [ax.images[0].get_clim() for ax in img_axes]
    assert clims[0] == clims[1]
    both = both[np.isfinite(both)]
    np.testing.assert_allclose(clims[0], np.percentile(both, plotting.FIGURE4_PERCENTILES))
    assert np.min(both) <= clims[0][0] < clims[0][1] <= np.max(both)
    assert np.mean((both >= clims[0][0]) & (both <= clims[0][1])) >= 0.98
    left = np.ma.filled(img_axes[0].images[0].get_array().astype(float), np.nan)
    right = np.ma.filled(img_axes[1].images[0].get_array().astype(float), np.nan)
    np.testing.assert_allclose(left[ref.workspace.mask], ref.range.minimum.lndet)
    np.testing.assert_allclose(right[ref.workspace.mask], ref.range.maximum.lndet)
    assert "minimised" in img_axes[0].get_title() and "maximised" in img_axes[1].get_title()


def _arrows(ax):
    return [p for p in ax.patches if isinstance(p, FancyArrowPatch)]


@pytest.mark.parametrize("design_id", DESIGN_IDS)
def test_draw_mechanism_marks_sea_and_via_at_their_joints(design_id):
    mech = design(design_id)
    sol = tuple([2] + [1] * (mech.n_legs - 1))
    x = plotting.well_conditioned_pose(mech, sol)
    fig = plotting.draw_mechanism(mech, sol, x=x)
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


def test_default_pose_is_well_conditioned():
    rng = np.random.default_rng(0)
    for design_id in rng.choice(DESIGN_IDS, size=3, replace=False):
        mech = design(str(design_id))
        x = plotting.well_conditioned_pose(mech)
        ws = workspace(mech, [1] * mech.n_legs, 41)
        cond = configure(mech, x[None], [1] * mech.n_legs).condition[0]
        assert cond >= 0.5 * ws.config.condition.max()


@pytest.mark.parametrize("x", [(3.0, 0.0), (0.0, 0.0)])
def test_draw_mechanism_unreachable_pose(x):
    # geometry A: 2-leg bases at (+-0.5, 0), reach [0.25, 0.75]; (0, 0) is reachable, (3, 0) is not
    mech = design("2R^R^R")
    if x == (0.0, 0.0):
        assert isinstance(plotting.draw_mechanism(mech, x=x), Figure)
    else:
        with pytest.raises(UnreachablePoseError, match="outside the workspace"):
            plotting.draw_mechanism(mech, x=x)


def test_design_overview_has_all_six_grouped():
    fig = plotting.design_overview()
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
    fig = plotting.base_geometry_figure(e=e)
    assert len(fig.axes) == 3
    for ax, n in zip(fig.axes, (2, 3, 4)):
        dots = [ln for ln in ax.lines if len(ln.get_xdata()) == n and ln.get_marker() == "o"]
        np.testing.assert_allclose(np.column_stack(dots[0].get_data()), symmetric_bases(n, e))
        circles = [p for p in ax.patches if hasattr(p, "get_radius")]
        assert any(math.isclose(c.get_radius(), e) and np.allclose(c.center, 0) for c in circles)
        texts = {t.get_text() for t in ax.texts}
        assert {"$e$", "$r$", "$l$", "$x$", "$y$", "$O$"} <= texts


@pytest.fixture(scope="module")
def small_fig():
    fig = Figure(figsize=(3.0, 2.0))
    fig.add_subplot().plot([0, 1], [0, 1])
    return fig


@pytest.mark.parametrize("ext", ["png", "svg", "pdf", "PNG"])
def test_save_figure_formats(tmp_path, small_fig, ext):
    path = tmp_path / f"f.{ext}"
    plotting.save_figure(small_fig, path, dpi=40)
    raw = path.read_bytes()
    if ext.lower() == "png":
        from PIL import Image
        with Image.open(path) as im:
            assert im.format == "PNG" and im.size == (120, 80)
    elif ext == "svg":
        assert ET.fromstring(raw).tag.endswith("svg")
    else:
        assert raw.startswith(b"%PDF")
    assert sorted(os.listdir(tmp_path)) == [path.name]  # no temporary file left


@pytest.mark.parametrize("name", ["f.jpg", "f", "f.png.txt", "f.eps"])
def test_save_figure_rejects_other_extensions(tmp_path, small_fig, name):
    with pytest.raises(OptionError, match=r"allowed: \.png, \.svg, \.pdf"):
        plotting.save_figure(small_fig, tmp_path / name)
    assert os.listdir(tmp_path) == []


def test_save_figure_failure_leaves_no_file(tmp_path, small_fig, monkeypatch):
    def broken(fh, **kw):
        fh.write(b"half")
        raise RuntimeError("renderer crashed")
    monkeypatch.setattr(small_fig, "savefig", broken)
    with pytest.raises(RuntimeError):
        plotting.save_figure(small_fig, tmp_path / "f.png")
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize("dpi", [0, -5, "x"])
def test_save_figure_rejects_bad_dpi(tmp_path, small_fig, dpi):
    with pytest.raises(OptionError, match="dpi"):
        plotting.save_figure(small_fig, tmp_path / "f.png", dpi=dpi)


def test_import_keeps_the_users_backend():
    code = ("import matplotlib, sys; matplotlib.use('svg'); import vsmlab.viz as P; "
            "from vsmlab.model import design; P.draw_mechanism(design('2R^2RR')); "
            "print(matplotlib.get_backend(), 'matplotlib.pyplot' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["svg", "False"]
