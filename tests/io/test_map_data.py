"""Tests of vsmlab.io._map_data: the numbers behind a map, as CSV or NPZ."""

import os

import numpy as np
import pytest

from vsmlab.analysis import map_quantity
from vsmlab.errors import OptionError
from vsmlab.io import DATA_FORMATS, map_data_format, write_map_data
from vsmlab.model import design

RES = 31


@pytest.fixture(scope="module")
def mapped():
    """The lndet-min map of 2R^R^R at geometry B, solution (2, 1)."""
    ws, values, _, _ = map_quantity(design("2R^R^R", r=0.4, l=0.4, e=0.5), (2, 1), "lndet-min", RES)
    return ws, values


def test_csv_round_trip(tmp_path, mapped):
    ws, values = mapped
    path = tmp_path / "d.csv"
    write_map_data(path, ws, values, "lndet-min")
    with open(path) as fh:
        assert fh.readline() == "x,y,lndet-min\n"
    table = np.loadtxt(path, delimiter=",", skiprows=1)
    assert table.shape == (ws.n_points, 3)
    np.testing.assert_array_equal(table[:, :2], ws.points)  # 17 significant digits: exact
    np.testing.assert_array_equal(table[:, 2], values)
    assert sorted(os.listdir(tmp_path)) == ["d.csv"]


def test_csv_keeps_nan_and_infinity(tmp_path, mapped):
    ws, values = mapped
    values = values.copy()
    values[0], values[1] = np.nan, -np.inf
    path = tmp_path / "d.csv"
    write_map_data(str(path), ws, values, "sv")
    back = np.loadtxt(path, delimiter=",", skiprows=1)[:, 2]
    assert np.isnan(back[0]) and back[1] == -np.inf
    np.testing.assert_array_equal(back[2:], values[2:])


def test_npz_round_trip(tmp_path, mapped):
    ws, values = mapped
    path = tmp_path / "d.NPZ"  # the extension is case-insensitive
    write_map_data(path, ws, values, "lndet-min")
    with np.load(path) as z:
        assert set(z.files) == {"x", "y", "value", "xs", "ys", "mask", "solution", "quantity"}
        np.testing.assert_array_equal(np.column_stack([z["x"], z["y"]]), ws.points)
        np.testing.assert_array_equal(z["value"], values)
        np.testing.assert_array_equal(z["xs"], ws.xs)
        np.testing.assert_array_equal(z["ys"], ws.ys)
        np.testing.assert_array_equal(z["mask"], ws.mask)
        assert z["mask"].shape == (RES, RES)
        assert tuple(z["solution"]) == (2, 1) and str(z["quantity"]) == "lndet-min"


@pytest.mark.parametrize("name,got", [("d.json", "extension '.json'"), ("d", "no extension"),
                                      ("d.csv.txt", "extension '.txt'"), ("d.png", "extension '.png'")])
def test_bad_extension_raises_with_the_allowed_list(tmp_path, mapped, name, got):
    ws, values = mapped
    with pytest.raises(OptionError) as info:
        write_map_data(tmp_path / name, ws, values, "sv")
    assert str(info.value) == (f"cannot write map data to {str(tmp_path / name)!r}: {got}; "
                               "allowed: .csv, .npz")
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize("name,fmt", [("a.csv", "csv"), ("a.CSV", "csv"), ("dir.x/a.npz", "npz")])
def test_map_data_format(name, fmt):
    assert map_data_format(name) == fmt
    assert fmt in DATA_FORMATS


def test_missing_folder(tmp_path, mapped):
    ws, values = mapped
    with pytest.raises(OptionError, match="does not exist"):
        write_map_data(tmp_path / "missing" / "d.csv", ws, values, "sv")
