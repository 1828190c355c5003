"""``vsmlab map --data``: the numbers behind a map, every column equal to the library's arrays."""

import numpy as np
import pytest

import vsmlab
from vsmlab.io import CERTIFICATE_COLUMNS, STIFFNESS_COLUMNS

RES = "25"


def _library(points, mech, sol, space="consistent") -> dict:
    """The library's arrays at exactly the poses written (whatever grid the map used)."""
    cfg = vsmlab.configure(mech, points, sol)
    rng = vsmlab.stiffness_range(cfg, space=space)
    lo, hi = rng.minimum, rng.maximum
    return {"lndet-min": lo.lndet, "lndet-max": hi.lndet, "sv": rng.sv, "lndet_min": lo.lndet,
            "lndet_max": hi.lndet, "kxx_min": lo.K[:, 0, 0], "kxy_min": lo.K[:, 0, 1], "kyy_min": lo.K[:, 1, 1],
            "kxx_max": hi.K[:, 0, 0], "kxy_max": hi.K[:, 0, 1], "kyy_max": hi.K[:, 1, 1],
            "condition": cfg.condition, "lndet_min_bound": lo.bound, "lndet_max_bound": hi.bound, "gap": rng.gap,
            "certified": rng.certified.astype(float), "point_class": rng.point_class}


@pytest.mark.parametrize("quantity", ["sv", "lndet-max", "condition"])
def test_map_data_csv_has_k_at_min_and_max_and_the_condition(run_cli, tmp_path, quantity):
    mech = vsmlab.design("3R^RR")
    data = tmp_path / "d.csv"
    code, _, err = run_cli("map", "3R^RR", "--solution", "1-2-1", "--quantity", quantity, "--resolution", RES,
                           "--dpi", "30", "--output", str(tmp_path / "m.png"), "--data", str(data))
    assert code == 0, err
    with open(data) as fh:
        lines = fh.read().splitlines()
    header = lines[0].split(",")
    assert header[:3] == ["x", "y", quantity]
    same = {quantity, quantity.replace("-", "_")}  # lndet-max is the column lndet_max, once
    assert header[3:] == [c for c in STIFFNESS_COLUMNS if c not in same] + list(CERTIFICATE_COLUMNS)
    cells = [line.split(",") for line in lines[1:]]
    assert all(row[-2] in ("true", "false") for row in cells)  # certified, as in the reach CSV
    assert all(row[-1] == "finite" for row in cells)  # the point's class (issue 21): no load, all finite
    assert all(c == repr(float(c)) for row in cells for c in row[:-2])  # the shortest text that reads back
    cols = {name: np.array([float(row[i]) for row in cells]) for i, name in enumerate(header[:-2])}
    points = vsmlab.workspace(mech, (1, 2, 1), resolution=int(RES)).points
    np.testing.assert_array_max_ulp(np.column_stack([cols["x"], cols["y"]]), points, maxulp=2)
    ref = _library(points, mech, (1, 2, 1))
    for name in header[2:-2]:
        np.testing.assert_array_equal(cols[name], ref[name], err_msg=name)


def test_map_data_npz_has_the_same_arrays(run_cli, tmp_path):
    mech = vsmlab.design("2R^R^R", r=0.4, l=0.4, e=0.5)
    data = tmp_path / "d.npz"
    code, _, err = run_cli("map", "2R^R^R", "--geometry", "0.4,0.4,0.5", "--solution", "[2, 1]",
                           "--preload-space", "paper", "--resolution", RES, "--dpi", "30",
                           "--output", str(tmp_path / "m.png"), "--data", str(data))
    assert code == 0, err
    with np.load(data) as z:
        assert set(STIFFNESS_COLUMNS) <= set(z.files)
        points = np.column_stack([z["x"], z["y"]])
        ref = _library(points, mech, (2, 1), space="paper")
        np.testing.assert_array_equal(z["value"], ref["sv"])
        for name in (*STIFFNESS_COLUMNS, *CERTIFICATE_COLUMNS):
            np.testing.assert_array_equal(z[name], ref[name], err_msg=name)
        assert tuple(z["solution"]) == (2, 1)


def test_map_help_lists_the_columns(run_cli):
    code, out, _ = run_cli("map", "--help")
    text = " ".join(out.split())
    assert "lndet_min, lndet_max, the entries kxx, kxy, kyy of K_x at the min and the max" in text


def test_map_data_under_a_load_gives_each_points_certificate(run_cli, tmp_path):
    data = tmp_path / "d.csv"
    code, _, err = run_cli("map", "4R^RR", "--load", "0,-5", "--cells", "12", "--dpi", "30",
                           "--output", str(tmp_path / "m.png"), "--data", str(data))
    assert code == 0, err
    with open(data) as fh:
        lines = fh.read().splitlines()
    header = lines[0].split(",")
    cols = {name: np.array([float(row.split(",")[i]) for row in lines[1:]]) for i, name in enumerate(header[:-2])}
    assert header[-5:] == list(CERTIFICATE_COLUMNS)
    assert all(row.endswith(",true,finite") for row in lines[1:]) and np.all(cols["gap"] <= 1e-6 * (1 + 1e-6))
    assert np.all(cols["lndet_max_bound"] >= cols["lndet_max"]) and np.all(cols["lndet_min_bound"] <= cols["lndet_min"])
