"""Tests of vsmlab.io._map_data: the numbers behind a map, as CSV or NPZ."""

import os

import numpy as np
import pytest

from vsmlab.analysis import POINT_CLASSES, map_quantity
from vsmlab.errors import OptionError
from vsmlab.errors import InputError
from vsmlab.io import (CERTIFICATE_COLUMNS, DATA_FORMATS, STIFFNESS_COLUMNS, SweepRow, float_text, map_data_format, read_sweep_csv,
                       write_map_data, write_sweep_csv)
from vsmlab.model import design

RES = 31


@pytest.fixture(scope="module")
def mapped_with_range():
    """The lndet-min map of 2R^R^R at geometry B, solution (2, 1), with its stiffness range."""
    ws, values, _, rng = map_quantity(design("2R^R^R", r=0.4, l=0.4, e=0.5), (2, 1), "lndet-min", RES)
    return ws, values, rng


@pytest.fixture(scope="module")
def mapped(mapped_with_range):
    return mapped_with_range[:2]


def library_columns(ws, rng) -> dict:
    """The library's arrays behind each column of STIFFNESS_COLUMNS."""
    lo, hi = rng.minimum, rng.maximum
    return {"lndet_min": lo.lndet, "lndet_max": hi.lndet, "kxx_min": lo.K[:, 0, 0], "kxy_min": lo.K[:, 0, 1],
            "kyy_min": lo.K[:, 1, 1], "kxx_max": hi.K[:, 0, 0], "kxy_max": hi.K[:, 0, 1],
            "kyy_max": hi.K[:, 1, 1], "condition": ws.config.condition, "lndet_min_bound": lo.bound,
            "lndet_max_bound": hi.bound, "gap": rng.gap, "certified": rng.certified.astype(float),
            "point_class": rng.point_class.astype(float)}


def read_csv_columns(path) -> dict:
    """A map-data CSV as {name: array}, every cell parsed by float() (what any reader does)."""
    with open(path) as fh:
        lines = fh.read().splitlines()
    names = lines[0].split(",")
    cells = [line.split(",") for line in lines[1:]]
    flag = {"true": 1.0, "false": 0.0}  # the certified column
    flag.update({name: float(code) for code, name in enumerate(POINT_CLASSES)})  # the point_class column
    return {name: np.array([flag[row[i]] if row[i] in flag else float(row[i]) for row in cells])
            for i, name in enumerate(names)}


def assert_bit_identical(a, b):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert a.shape == b.shape
    nan = np.isnan(b)
    assert np.array_equal(np.isnan(a), nan)
    assert np.array_equal(a[~nan].view(np.int64), b[~nan].view(np.int64))  # every bit, the sign of 0 too


def test_csv_round_trip(tmp_path, mapped):
    ws, values = mapped
    path = tmp_path / "d.csv"
    write_map_data(path, ws, values, "lndet-min")
    with open(path) as fh:
        assert fh.readline() == "x,y,lndet-min\n"
    table = np.loadtxt(path, delimiter=",", skiprows=1)
    assert table.shape == (ws.n_points, 3)
    # the grid's coordinates, the shortest decimal within 2 ulps (no -0.024960000000000003 tails)
    np.testing.assert_array_max_ulp(table[:, :2], ws.points, maxulp=2)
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
    import zipfile
    with zipfile.ZipFile(path) as zf:  # compressed: a third smaller at the default grid
        assert {info.compress_type for info in zf.infolist()} == {zipfile.ZIP_DEFLATED}


@pytest.mark.parametrize("name,got", [("d.json", "extension '.json'"), ("d", "no extension"),
                                      ("d.csv.txt", "extension '.txt'"), ("d.png", "extension '.png'")])
def test_bad_extension_raises_with_the_allowed_list(tmp_path, mapped, name, got):
    ws, values = mapped
    with pytest.raises(OptionError) as info:
        write_map_data(tmp_path / name, ws, values, "sv")
    assert str(info.value) == (f"cannot write map data to {str(tmp_path / name)!r}: {got}; "
                               "allowed: .csv, .csv.gz, .npz")
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize("name,fmt", [("a.csv", "csv"), ("a.CSV", "csv"), ("dir.x/a.npz", "npz"), ("a.csv.gz", "csv.gz"),
                                      ("A.CSV.GZ", "csv.gz"), ("dir.csv.gz/a.csv", "csv")])
def test_map_data_format(name, fmt):
    assert map_data_format(name) == fmt
    assert fmt in DATA_FORMATS


def test_missing_folder(tmp_path, mapped):
    ws, values = mapped
    with pytest.raises(OptionError, match="does not exist"):
        write_map_data(tmp_path / "missing" / "d.csv", ws, values, "sv")


def test_csv_with_the_stiffness_range_has_every_column(tmp_path, mapped_with_range):
    ws, values, rng = mapped_with_range
    path = tmp_path / "d.csv"
    write_map_data(path, ws, values, "lndet-min", rng)
    cols = read_csv_columns(path)
    assert list(cols) == ["x", "y", "lndet-min", *STIFFNESS_COLUMNS[1:], *CERTIFICATE_COLUMNS]  # lndet_min once
    assert list(CERTIFICATE_COLUMNS) == ["lndet_min_bound", "lndet_max_bound", "gap", "certified", "point_class"]
    assert list(STIFFNESS_COLUMNS) == ["lndet_min", "lndet_max", "kxx_min", "kxy_min", "kyy_min", "kxx_max",
                                       "kxy_max", "kyy_max", "condition"]
    np.testing.assert_array_max_ulp(cols["x"], ws.points[:, 0], maxulp=2)
    np.testing.assert_array_max_ulp(cols["y"], ws.points[:, 1], maxulp=2)
    assert_bit_identical(cols["lndet-min"], values)
    for name, ref in library_columns(ws, rng).items():
        assert_bit_identical(cols["lndet-min" if name == "lndet_min" else name], ref)
    # the entries are those of the symmetric K_x
    np.testing.assert_array_equal(rng.minimum.K[:, 0, 1], rng.minimum.K[:, 1, 0])


def test_csv_names_the_condition_once(tmp_path, mapped_with_range):
    ws, _, rng = mapped_with_range
    path = tmp_path / "c.csv"
    write_map_data(path, ws, ws.config.condition, "condition", rng)
    with open(path) as fh:
        header = fh.readline().strip().split(",")
    assert header == ["x", "y", "condition", *STIFFNESS_COLUMNS[:-1], *CERTIFICATE_COLUMNS]


def test_npz_with_the_stiffness_range_has_the_same_arrays(tmp_path, mapped_with_range):
    ws, values, rng = mapped_with_range
    path = tmp_path / "d.npz"
    write_map_data(path, ws, values, "lndet-min", rng)
    with np.load(path) as z:
        assert set(z.files) == {"x", "y", "value", "xs", "ys", "mask", "solution", "quantity", *STIFFNESS_COLUMNS,
                                *CERTIFICATE_COLUMNS}
        for name, ref in library_columns(ws, rng).items():
            assert_bit_identical(z[name], ref)


def test_a_range_of_other_poses_is_refused(tmp_path, mapped_with_range):
    ws, values, rng = mapped_with_range
    other = map_quantity(design("2R^R^R", r=0.4, l=0.4, e=0.5), (1, 1), "sv", RES)[3]
    with pytest.raises(InputError, match=r"not that of the \d+ points of the workspace \(solution \(2, 1\)\)"):
        write_map_data(tmp_path / "d.csv", ws, values, "sv", other)
    fewer = map_quantity(design("2R^R^R", r=0.4, l=0.4, e=0.5), (2, 1), "sv", RES - 10)[3]
    with pytest.raises(InputError, match="is not that of"):
        write_map_data(tmp_path / "d.npz", ws, values, "sv", fewer)
    with pytest.raises(InputError, match="workspace has"):
        write_map_data(tmp_path / "d.csv", ws, values[:-1], "sv")
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize("value, text", [(0.1, "0.1"), (0.0468875, "0.0468875"), (1 / 3, "0.3333333333333333"),
                                         (0.046887500000000276, "0.046887500000000276"), (-0.0, "-0.0"),
                                         (1e-300, "1e-300"), (2.0, "2.0"), (np.float64(0.2), "0.2"),
                                         (np.nan, "nan"), (-np.inf, "-inf"), (np.inf, "inf")])
def test_float_text_is_the_shortest_that_round_trips(value, text):
    assert float_text(value) == text
    if np.isfinite(value):
        assert float(text) == value and np.signbit(float(text)) == np.signbit(value)


def test_csv_floats_are_short_and_read_back_bit_identical(tmp_path, mapped_with_range):
    """Every number: the shortest repr that reads back to the same bits (no %.17g tails like 0.10000000000000001)."""
    ws, values, rng = mapped_with_range
    rnd = np.random.default_rng(7)
    values = values.copy()
    values[:20] = rnd.normal(size=20) * 10.0 ** rnd.integers(-12, 12, size=20)
    values[20:23] = [0.1, -0.0, 1 / 3]
    path = tmp_path / "d.csv"
    write_map_data(path, ws, values, "sv", rng)
    with open(path) as fh:
        lines = fh.read().splitlines()
    cells = [c for line in lines[1:] for c in line.split(",")[:-2]]
    assert all(c == repr(float(c)) for c in cells)  # shortest: repr of what it reads back as
    assert {line.split(",")[-2] for line in lines[1:]} <= {"true", "false"}  # certified, as in reach
    assert {line.split(",")[-1] for line in lines[1:]} <= set(POINT_CLASSES)  # the class by name (issue 21)
    assert "0.1" in lines[21].split(",") and "0.10000000000000001" not in "".join(lines)
    assert_bit_identical(read_csv_columns(path)["sv"], values)
    assert_bit_identical(np.loadtxt(path, delimiter=",", skiprows=1, usecols=2), values)


def test_sweep_csv_floats_read_back_bit_identical(tmp_path):
    rows = [SweepRow("3R^RR", 0.5, 0.25, 0.5, (1, 2, 1), 1 / 3, 13, 0.046887500000000276),
            SweepRow("3R^RR", 0.5, 0.25, 0.5, (2, 1, 1), 0.1, 12, 0.0468875),
            SweepRow("3R^RR", 0.5, 0.25, 0.5, (2, 2, 1), None, 0, 0.0)]
    path = tmp_path / "s.csv"
    write_sweep_csv(rows, path, 21, "consistent")
    back, settings = read_sweep_csv(path)
    assert back == rows and settings == {(21, "consistent")}
    for a, b in zip(back, rows):
        assert repr(a.area) == repr(b.area) and repr(a.wssm) == repr(b.wssm)
    with open(path) as fh:
        text = fh.read()
    assert ",1-2-1,0.3333333333333333,13,0.046887500000000276," in text and ",2-1-1,0.1,12,0.0468875," in text


def test_csv_has_the_quantity_once_and_grid_coordinates_without_round_off(tmp_path):
    from vsmlab.analysis import map_quantity
    from vsmlab.io import grid_text
    from vsmlab.model import design
    ws, values, _, rng = map_quantity(design("4R^RR", r=0.4, l=0.4, e=0.5), (1, 1, 1, 1), "lndet-max", cells=40)
    path = tmp_path / "d.csv"
    write_map_data(path, ws, values, "lndet-max", rng)
    lines = path.read_text().splitlines()
    header = lines[0].split(",")
    assert header.count("lndet-max") == 1 and "lndet_max" not in header  # was both, the same numbers twice
    assert "lndet_min" in header
    xs = {row.split(",")[0] for row in lines[1:]}
    assert all(len(x) <= 12 for x in xs), sorted(xs, key=len)[-3:]  # the fitted grid's decimals, no tails
    assert set(grid_text(ws.xs)) >= xs
    assert grid_text([-0.024960000000000003])[0] == "-0.02496"


def test_orientation_data_npz_round_trip_compressed(tmp_path):
    import zipfile

    from vsmlab.analysis import orientation_map
    from vsmlab.io import ORIENTATION_COLUMNS, write_orientation_data
    om = orientation_map(design("4R^RR", platform=0.1), resolution=21, samples=36)
    path = tmp_path / "o.npz"
    write_orientation_data(path, om)
    with np.load(path) as z:
        assert set(z.files) == {"xs", "ys", "phis", "count", "solution", *ORIENTATION_COLUMNS}
        np.testing.assert_array_equal(z["count"], om.count)
        np.testing.assert_array_equal(z["span_deg"], np.round(np.degrees(om.span[om.reachable]), 9))
    with zipfile.ZipFile(path) as zf:
        assert {info.compress_type for info in zf.infolist()} == {zipfile.ZIP_DEFLATED}


def test_gzip_csv_is_the_csv_text_compressed_and_deterministic(tmp_path, mapped):
    import gzip
    ws, values = mapped
    write_map_data(tmp_path / "a.csv", ws, values, "sv")
    write_map_data(tmp_path / "a.csv.gz", ws, values, "sv")
    write_map_data(tmp_path / "b.csv.gz", ws, values, "sv")
    plain = (tmp_path / "a.csv").read_bytes()
    packed = (tmp_path / "a.csv.gz").read_bytes()
    assert gzip.decompress(packed) == plain
    assert len(packed) < len(plain) / 2
    assert packed == (tmp_path / "b.csv.gz").read_bytes()  # no time or name in the gzip header
