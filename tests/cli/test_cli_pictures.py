"""Tests of the picture commands ``vsmlab map`` and ``vsmlab draw``: files written through vsmlab.viz and
vsmlab.io, and their option checks."""

import os
import subprocess
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from vsmlab.analysis import wssm
from vsmlab.model import design

RES = "41"


def check_image(path, fmt):
    raw = path.read_bytes()
    if fmt == "png":
        from PIL import Image
        with Image.open(path) as im:
            assert im.format == "PNG"
            return im.size
    if fmt == "svg":
        root = ET.fromstring(raw)
        assert root.tag.endswith("svg")
        return None
    assert raw.startswith(b"%PDF") and b"%%EOF" in raw[-64:]
    return None


@pytest.mark.parametrize("fmt", ["png", "svg", "pdf"])
def test_map_writes_the_requested_format(tmp_path, run_cli, fmt):
    out = tmp_path / f"m.{fmt}"
    status, stdout, err = run_cli("map", "4R^RR", "--geometry", "0.4,0.4,0.5", "--solution", "1,1,1,1",
                                  "--resolution", RES, "--ellipses", "--dpi", "50", "--output", str(out))
    assert status == 0, err
    assert err.strip() == f"wrote {out}"
    size = check_image(out, fmt)
    if fmt == "png":  # the map figure is 6.4 x 5.4 inches
        assert size == (320, 270)
    assert sorted(os.listdir(tmp_path)) == [out.name]


@pytest.mark.parametrize("quantity,ext", [("lndet-min", "csv"), ("sv", "npz"), ("condition", "csv"),
                                          ("lndet-max", "npz")])
def test_map_data_equals_library_arrays(tmp_path, run_cli, quantity, ext):
    mech = design("2R^R^R", r=0.4, l=0.4, e=0.5)
    sol = (2, 1)
    ref = wssm(mech, sol, resolution=int(RES))
    expected = {"lndet-min": ref.range.minimum.lndet, "lndet-max": ref.range.maximum.lndet, "sv": ref.sv,
                "condition": ref.workspace.config.condition}[quantity]
    data = tmp_path / f"d.{ext}"
    status, _, err = run_cli("map", "2R^R^R", "--geometry", "0.4,0.4,0.5", "--solution", "2,1", "--quantity",
                             quantity, "--resolution", RES, "--output", str(tmp_path / "m.png"), "--data",
                             str(data))
    assert status == 0, err
    assert err.splitlines() == [f"wrote {tmp_path / 'm.png'}", f"wrote {data}"]
    ws = ref.workspace
    if ext == "csv":
        with open(data) as fh:
            assert fh.readline().strip().split(",")[:3] == ["x", "y", quantity]
        table = np.loadtxt(data, delimiter=",", skiprows=1, usecols=(0, 1, 2))  # the last column is true/false
        np.testing.assert_array_max_ulp(table[:, :2], ws.points, maxulp=2)  # as the grid defines them
        np.testing.assert_array_equal(table[:, 2], expected)
    else:
        with np.load(data) as z:  # closed at once: pytest turns the unclosed file's ResourceWarning into an error
            np.testing.assert_array_equal(np.column_stack([z["x"], z["y"]]), ws.points)
            np.testing.assert_array_equal(z["value"], expected)
            np.testing.assert_array_equal(z["xs"], ws.xs)
            np.testing.assert_array_equal(z["ys"], ws.ys)
            np.testing.assert_array_equal(z["mask"], ws.mask)
            assert tuple(z["solution"]) == sol and str(z["quantity"]) == quantity


def test_map_paper_preload_space_changes_the_numbers(tmp_path, run_cli):
    values = {}
    for space in ("consistent", "paper"):
        data = tmp_path / f"{space}.csv"
        status, _, err = run_cli("map", "3R^RR", "--resolution", RES, "--preload-space", space, "--output",
                                 str(tmp_path / f"{space}.png"), "--data", str(data))
        assert status == 0, err
        values[space] = np.loadtxt(data, delimiter=",", skiprows=1, usecols=2)
    ref = wssm(design("3R^RR"), (1, 1, 1), resolution=int(RES), space="paper")
    np.testing.assert_array_equal(values["paper"], ref.sv)
    assert not np.allclose(values["paper"], values["consistent"])


@pytest.mark.parametrize("argv,message", [
    (["map", "2R^2RR", "--quantity", "stiffness"], "invalid choice: 'stiffness'"),
    (["map", "2R^2RR", "--output", "OUT/m.jpg"], "allowed: .png, .svg, .pdf"),
    (["map", "2R^2RR", "--output", "OUT/m.png", "--data", "OUT/d.json"], "allowed: .csv, .csv.gz, .npz"),
    (["map", "2R^2RR", "--output", "OUT/m.png", "--resolution", "1"], "resolution 1 is too small"),
    (["map", "2R^2RR", "--output", "OUT/m.png", "--solution", "1,3"], "must be 1 or 2"),
    (["map", "9R^RR", "--output", "OUT/m.png"], "unknown design '9R^RR'"),
    (["map", "2R^2RR", "--output", "OUT/missing/m.png"], "does not exist"),
    (["draw", "2R^R^R", "--at", "2,0", "--output", "OUT/d.png"], "outside the workspace"),
    (["draw", "2R^R^R", "--at", "nan,0", "--output", "OUT/d.png"], "finite"),
    (["draw", "2R^R^R", "--output", "OUT/d.gif"], "allowed: .png, .svg, .pdf"),
    (["draw", "--overview", "2R^R^R", "--output", "OUT/d.png"], "do not give a design id"),
    (["draw", "--base-geometry", "--at", "0,0", "--output", "OUT/d.png"], "do not give --at"),
    (["draw", "--overview", "--base-geometry", "--output", "OUT/d.png"], "not allowed with"),
])
def test_bad_options_give_one_line_and_no_file(tmp_path, run_cli, argv, message):
    argv = [a.replace("OUT", str(tmp_path)) for a in argv]
    status, stdout, err = run_cli(*argv)
    assert status == 2
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("vsmlab: error: ") and message in lines[0], err
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize("extra,fmt", [(["2R^2RR", "--solution", "2,1"], "png"),
                                       (["4R^RR", "--at", "0.05,-0.02"], "svg"),
                                       (["--overview", "--geometry", "0.4,0.4,0.5"], "pdf"),
                                       (["--base-geometry"], "png")])
def test_draw_writes_the_requested_format(tmp_path, run_cli, extra, fmt):
    out = tmp_path / f"d.{fmt}"
    status, _, err = run_cli("draw", *extra, "--dpi", "40", "--output", str(out))
    assert status == 0, err
    assert err.strip() == f"wrote {out}"
    size = check_image(out, fmt)
    if fmt == "png":
        assert size[0] > 200 and size[1] > 150
    assert sorted(os.listdir(tmp_path)) == [out.name]


def test_draw_default_output_names(tmp_path, run_cli, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for extra, name in ((["3R^RR"], "mechanism.png"), (["--base-geometry"], "base_geometry.png")):
        status, _, err = run_cli("draw", *extra, "--dpi", "30")
        assert status == 0 and err.strip() == f"wrote {name}", err
    assert sorted(os.listdir(tmp_path)) == ["base_geometry.png", "mechanism.png"]


def test_entry_point_error_has_no_traceback(tmp_path):
    out = tmp_path / "m.png"
    proc = subprocess.run([sys.executable, "-m", "vsmlab.cli", "map", "2R^2RR", "--quantity", "sv",
                           "--output", str(tmp_path / "m.tiff")], capture_output=True, text=True)
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr
    assert not out.exists() and os.listdir(tmp_path) == []


def _capture_plot_map(monkeypatch):
    import vsmlab.viz
    seen = {}
    real = vsmlab.viz.plot_map

    def spy(ws, values, **kw):
        seen.update(ws=ws, title=kw.get("title"))
        return real(ws, values, **kw)

    monkeypatch.setattr(vsmlab.viz, "plot_map", spy)
    return seen


def test_map_defaults_to_the_fitted_grid(tmp_path, run_cli, monkeypatch):
    from vsmlab.analysis import FIGURE_CELLS, workspace_fitted
    seen = _capture_plot_map(monkeypatch)
    status, _, err = run_cli("map", "3R^RR", "--dpi", "30", "--output", str(tmp_path / "m.png"))
    assert status == 0, err
    ws = seen["ws"]
    ref = workspace_fitted(design("3R^RR"), (1, 1, 1), FIGURE_CELLS)
    assert ws.fitted and np.array_equal(ws.xs, ref.xs) and np.array_equal(ws.ys, ref.ys)
    assert seen["title"].endswith(ref.grid_text())
    # an explicit --resolution is the paper's grid, as before
    status, _, err = run_cli("map", "3R^RR", "--resolution", RES, "--dpi", "30", "--output", str(tmp_path / "p.png"))
    assert status == 0, err
    assert not seen["ws"].fitted and seen["ws"].resolution == int(RES)
    assert seen["title"].endswith(f"paper grid N={RES}")


def test_map_help_says_which_grid(run_cli):
    from vsmlab.analysis import FIGURE_CELLS
    status, out, _ = run_cli("map", "--help")
    assert status == 0
    text = " ".join(out.split())
    assert "paper's grid" in text and f"{FIGURE_CELLS} square cells across" in text and "fitted" in text
    assert "scale circle" in text


def test_draw_base_geometry_draws_the_given_r_and_l(tmp_path, run_cli, monkeypatch):
    import vsmlab.viz
    calls = []
    real = vsmlab.viz.base_geometry_figure
    monkeypatch.setattr(vsmlab.viz, "base_geometry_figure", lambda **kw: calls.append(kw) or real(**kw))
    status, _, err = run_cli("draw", "--base-geometry", "--geometry", "0.3,0.3,0.4", "--dpi", "30", "--output",
                             str(tmp_path / "b.png"))
    assert status == 0, err
    assert calls == [{"e": 0.4, "r": 0.3, "l": 0.3}]


def test_map_cells_sets_the_fitted_grid(tmp_path, run_cli, monkeypatch):
    seen = _capture_plot_map(monkeypatch)
    status, _, err = run_cli("map", "3R^RR", "--cells", "40", "--dpi", "30", "--output", str(tmp_path / "m.png"))
    assert status == 0, err
    assert seen["ws"].fitted and max(seen["ws"].mask.shape) == 41
    for argv, message in ((["--cells", "1"], "cells 1 must be"), (["--cells", "40", "--resolution", "41"],
                                                                  "not allowed with")):
        status, _, err = run_cli("map", "3R^RR", *argv, "--output", str(tmp_path / "bad.png"))
        assert status == 2 and message in err and err.count("\n") == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.png"]
