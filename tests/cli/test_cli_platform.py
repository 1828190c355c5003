"""The command line with a platform (issue 15): --platform, --orientation, --characteristic-length, --at X,Y,PHI,
the orientation map; bad input gives one line on stderr, exit status 2 and no file."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

ACCEPTANCE = ["point", "4R^RR", "--geometry", "0.4,0.4,0.5", "--platform", "0.15", "--solution", "1,2,1,1", "--at",
              "0.05,-0.03,11.5", "--format", "json"]


def test_point_of_a_platform_in_json(run_cli):
    status, out, err = run_cli(*ACCEPTANCE)
    assert status == 0, err
    data = json.loads(out)
    assert data["x"] == [0.05, -0.03] and data["phi_deg"] == 11.5
    assert data["platform"]["radius"] == 0.15 and data["platform"]["characteristic_length"] == 0.15
    assert np.shape(data["max"]["K"]) == (3, 3) and len(data["max"]["residual_force"]) == 3
    assert data["method"] == "exact" and data["certified"] and data["load"] == [0.0, 0.0, 0.0]
    assert data["sv"] == pytest.approx(data["max"]["lndet"] - data["min"]["lndet"])
    K = np.array(data["max"]["K"])
    np.testing.assert_allclose(K, K.T, atol=1e-12)
    assert np.all(np.linalg.eigvalsh(K) > 0)
    # the same numbers from the library, phi in radians there
    import vsmlab
    mech = vsmlab.design("4R^RR", r=0.4, l=0.4, platform=0.15)
    cfg = vsmlab.configure(mech, [[0.05, -0.03, math.radians(11.5)]], (1, 2, 1, 1))
    assert vsmlab.stiffness_range(cfg).sv[0] == pytest.approx(data["sv"], abs=1e-12)


def test_point_of_a_platform_in_text_and_a_characteristic_length(run_cli):
    status, out, err = run_cli("point", "--mechanism", "examples/4RhRR-platform.toml", "--at", "0.05,-0.03,11.5",
                               "--characteristic-length", "0.3")
    assert status == 0, err
    assert "phi = 11.5 deg" in out and "characteristic length 0.3" in out and "K_x = [[" in out
    assert out.count("], [") >= 4  # two 3x3 matrices


def test_a_platforms_k_d_range_at_a_point(run_cli):
    status, out, err = run_cli(*ACCEPTANCE, "--direction", "30")
    assert status == 0, err
    kd = json.loads(out)["kdir"]
    assert kd["direction_deg"] == 30.0 and kd["certified"]
    assert kd["min_bound"] <= kd["min"] < kd["max"] <= kd["max_bound"]
    assert kd["max_bound"] - kd["max"] <= 1e-6 * kd["max"] and kd["min"] - kd["min_bound"] <= 1e-6 * kd["min"]
    # a translation along d at a fixed orientation: d^T K_X d at the extremes' K_X lies in the range
    import vsmlab
    mech = vsmlab.design("4R^RR", r=0.4, l=0.4, platform=0.15)
    cfg = vsmlab.configure(mech, [[0.05, -0.03, math.radians(11.5)]], (1, 2, 1, 1))
    r = vsmlab.analysis.directional_range(cfg, "kdir", direction=30.0)
    d = np.array([math.cos(math.radians(30.0)), math.sin(math.radians(30.0)), 0.0])
    assert d @ r.maximum.K[0] @ d == pytest.approx(kd["max"], rel=1e-12)


def test_a_control_map_of_a_platform(run_cli, tmp_path):
    target = tmp_path / "lmin.png"
    status, out, err = run_cli("map", "4R^RR", "--platform", "0.1", "--quantity", "lambda-min-range", "--cells", "24",
                               "--load", "0,-2", "--output", str(target), "--data", str(tmp_path / "lmin.csv"))
    assert status == 0, err
    assert target.stat().st_size > 10_000
    rows = [r.split(",") for r in (tmp_path / "lmin.csv").read_text().splitlines()]
    head = rows[0]
    assert len(rows) > 20 and head[-1] == "phi"
    assert all(r[head.index("certified")] == "true" and float(r[-1]) == 0.0 for r in rows[1:])


def test_table_of_platforms(run_cli):
    status, out, err = run_cli("table", "--platform", "0.1", "--orientation", "30", "--resolution", "31",
                               "--format", "json")
    assert status == 0, err
    assert "cannot hold a platform" in err and len(err.strip().splitlines()) == 1
    data = json.loads(out)
    assert data["platform"] == {"radius": 0.1, "orientation_deg": pytest.approx(30.0)}
    assert {r["design"] for r in data["rows"]} == {"R^R^R+R^RR", "2R^R^R", "3R^RR", "4R^RR"}
    cells = {(r["design"], tuple(r["solution"])): r["wssm"] for r in data["rows"]}
    assert cells[("3R^RR", (1, 1, 1))] == 0.0  # p = 3: no preload space
    # a quarter turn relabels the legs of 4R^RR and keeps phi
    assert cells[("4R^RR", (2, 1, 1, 1))] == pytest.approx(cells[("4R^RR", (1, 2, 1, 1))], abs=1e-9)
    status, out, err = run_cli("table", "--platform", "0.1", "--orientation", "30", "--resolution", "31",
                               "--design", "4R^RR")
    assert status == 0 and "platform a=0.1 at phi=30 deg" in out


def test_map_draw_and_orientation_map(run_cli, tmp_path):
    png, csv = tmp_path / "m.png", tmp_path / "m.csv"
    status, _, err = run_cli("map", "4R^RR", "--platform", "0.1", "--orientation", "20", "--cells", "40",
                             "--output", png, "--data", csv, "--ellipses")
    assert status == 0, err
    head = csv.read_text().splitlines()[0].split(",")
    assert head[-12:-5] == ["phi", "kxphi_min", "kyphi_min", "kphiphi_min", "kxphi_max", "kyphi_max", "kphiphi_max"]
    assert head[-5:] == ["lndet_min_bound", "lndet_max_bound", "gap", "certified", "point_class"]
    row = csv.read_text().splitlines()[1].split(",")
    assert float(row[head.index("phi")]) == pytest.approx(math.radians(20))
    om_png, om_csv = tmp_path / "om.png", tmp_path / "om.csv"
    status, _, err = run_cli("map", "4R^RR", "--platform", "0.1", "--quantity", "orientation-range", "--resolution",
                             "31", "--output", om_png, "--data", om_csv)
    assert status == 0, err
    assert om_png.stat().st_size > 10_000
    lines = om_csv.read_text().splitlines()
    assert lines[0] == "x,y,phi_lo_deg,phi_hi_deg,span_deg,measure_deg" and len(lines) > 10
    d = tmp_path / "d.png"
    for extra in (["--at", "0.02,0.01,15"], ["--orientation", "30"]):
        status, _, err = run_cli("draw", "4R^RR", "--platform", "0.15", *extra, "--output", d)
        assert status == 0, err and d.exists()


def test_sweep_of_platforms(run_cli, tmp_path):
    out = tmp_path / "s.csv"
    status, _, err = run_cli("sweep", "2R^R^R", "--platform", "0.1", "--orientation", "10", "--r", "0.5", "--l",
                             "0.4", "--resolution", "21", "--scheduler", "serial", "--no-plot", "--output", out)
    assert status == 0, err
    # the settings column, then the counts (infeasible, unstable, unbounded, averaged) and the gap (issue 21)
    assert ",consistent;platform=0.1;phi=10,0,0,0,49,0" in out.read_text().splitlines()[1]


@pytest.mark.parametrize("argv, match", [
    (["point", "4R^RR", "--platform", "0.1", "--at", "0,0"], "must be X,Y,PHI"),
    (["point", "4R^RR", "--at", "0,0,10"], "point end-effector"),
    (["point", "4R^RR", "--platform", "-0.1", "--at", "0,0,0"], "platform radius"),
    (["point", "4R^RR", "--platform", "big", "--at", "0,0,0"], "platform radius"),
    (["point", "2R^2RR", "--platform", "0.1", "--at", "0,0,0"], "cannot hold a platform"),
    (["point", "--mechanism", "examples/4RhRR.toml", "--platform", "0.1", "--at", "0,0,0"], "sets its own"),
    (["point", "4R^RR", "--characteristic-length", "0.2", "--at", "0,0"], "applies to a platform"),
    (["point", "4R^RR", "--platform", "0.1", "--characteristic-length", "0", "--at", "0,0,0"], "positive"),
    (["point", "4R^RR", "--platform", "0.1", "--at", "0,0,nan"], "finite"),
    (["table", "--orientation", "30", "--resolution", "21"], "applies to a platform"),
    (["table", "--platform", "0.1", "--orientation", "x", "--resolution", "21"], "degrees"),
    (["table", "--platform", "0.1", "--design", "R^2RR+R^RR", "--resolution", "21"], "cannot hold a platform"),
    (["map", "4R^RR", "--quantity", "orientation-range"], "needs a platform"),
    (["map", "4R^RR", "--platform", "0.1", "--quantity", "orientation-range", "--cells", "50"], "do not apply"),
    (["draw", "4R^RR", "--platform", "0.1", "--at", "0,0,0", "--orientation", "10"], "has its own"),
    (["draw", "--overview", "--platform", "0.1"], "do not give"),
    (["sweep", "4R^RR", "--orientation", "10", "--r", "0.5", "--l", "0.4", "--scheduler", "serial"], "platform"),
])
def test_bad_platform_input(run_cli, tmp_path, argv, match):
    target = tmp_path / "out.png"
    argv = argv + (["--output", target] if argv[0] in ("map", "draw", "sweep", "table") else [])
    if argv[0] == "sweep":
        argv[-1] = tmp_path / "out.csv"
    status, out, err = run_cli(*argv)
    assert status == 2, err
    assert match in err and len(err.strip().splitlines()) == 1 and err.startswith("vsmlab: error: ")
    assert not list(tmp_path.iterdir())  # nothing written, not even half
