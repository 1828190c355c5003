"""The stiffness-control commands (issue 12): ``preload``, ``reach``, ``map --quantity kdir-range``,
``point --direction``; bad input gives one line, the right exit status and no file."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

GEOM = ("--geometry", "0.4,0.4,0.5")
JSON_FIELDS = ["design", "solution", "x", "load", "target", "reachable", "K", "lndet", "error", "preload", "torque",
               "deflection", "motor", "spring_energy"]


def _rows(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def _one_error_line(err):
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("vsmlab: error: "), err
    return lines[0]


def test_preload_json_reachable_target(run_cli):
    status, out, err = run_cli("preload", "4R^RR", *GEOM, "--solution", "1-1-1-1", "--at", "0,0", "--target-lndet",
                               "9", "--format", "json")
    assert status == 0, err
    data = json.loads(out)
    assert list(data) == JSON_FIELDS
    assert data["reachable"] is True and data["target"] == {"lndet": 9.0}
    assert abs(data["lndet"] - 9.0) <= 1e-8 * 9.0
    K = np.array(data["K"])
    assert np.isclose(np.log(np.linalg.det(K)), 9.0, atol=1e-8)
    assert len(data["motor"]) == len(data["deflection"]) == 4 and len(data["preload"]) == 2


def test_preload_json_unreachable_target_gives_the_nearest(run_cli):
    status, out, err = run_cli("preload", "4R^RR", *GEOM, "--at", "0,0", "--target-k", "60,5,80", "--format", "json")
    assert status == 0
    assert "not reachable" in err and len(err.splitlines()) == 1
    data = json.loads(out)
    assert data["reachable"] is False and data["error"] > 0.1
    assert data["target"] == {"kxx": 60.0, "kxy": 5.0, "kyy": 80.0}


def test_preload_lndet_far_outside_the_range_is_unreachable_with_the_nearest(run_cli):
    status, out, err = run_cli("preload", "4R^RR", *GEOM, "--at", "0.1,0", "--target-lndet", "40", "--format",
                               "json")
    assert status == 0
    data = json.loads(out)
    status, out2, _ = run_cli("point", "4R^RR", *GEOM, "--at", "0.1,0", "--format", "json")
    top = json.loads(out2)["max"]["lndet"]
    assert data["reachable"] is False and abs(data["lndet"] - top) < 1e-8
    assert abs(data["error"] - (40.0 - top)) < 1e-8


def test_preload_kdir_text(run_cli):
    status, out, err = run_cli("preload", "2R^2RR", "--at", "0,0.3", "--direction", "45", "--target-kdir", "60")
    assert status == 0, err
    assert "reached" in out and "motors:" in out and "leg1.base.2" in out


@pytest.mark.parametrize("argv,what", [
    (("--target-k", "1,2,1"), "positive definite"),
    (("--direction", "nan", "--target-kdir", "5"), "finite"),
    (("--target-kdir", "5"), "--direction"),
    (("--target-lndet", "9", "--target-k", "60,0,60"), "one target"),
    ((), "one target"),
])
def test_preload_bad_input_one_line_exit_2(run_cli, argv, what):
    status, out, err = run_cli("preload", "4R^RR", "--at", "0,0", *argv)
    assert status == 2 and out == ""
    assert what in _one_error_line(err)


def _write_path(path, header, rows):
    path.write_text(",".join(header) + "\n" + "\n".join(",".join(map(str, r)) for r in rows) + "\n")


def test_preload_path_missing_columns_leaves_no_file(run_cli, tmp_path):
    src = tmp_path / "path.csv"
    _write_path(src, ["x", "y", "kxx"], [[0, 0, 60]])
    out = tmp_path / "out.csv"
    status, stdout, err = run_cli("preload", "4R^RR", "--path", src, "--output", out)
    assert status == 2 and "no target columns" in _one_error_line(err)
    assert not out.exists() and list(tmp_path.iterdir()) == [src]
    _write_path(src, ["x", "lndet"], [[0, 9]])
    status, _, err = run_cli("preload", "4R^RR", "--path", src, "--output", out)
    assert status == 2 and "missing column(s) y" in _one_error_line(err)
    _write_path(src, ["x", "y", "lndet"], [[0, "zero", 9]])
    status, _, err = run_cli("preload", "4R^RR", "--path", src, "--output", out)
    assert status == 2 and "line 2" in _one_error_line(err)
    assert not out.exists()


def test_preload_path_leaving_the_workspace_flags_the_row(run_cli, tmp_path):
    src = tmp_path / "path.csv"
    _write_path(src, ["x", "y", "lndet"], [[0.0, 0.0, 9.5], [0.02, 0.0, 9.5], [0.9, 0.0, 9.5], [0.04, 0.0, 9.5]])
    out = tmp_path / "out.csv"
    plot = tmp_path / "path.png"
    status, stdout, err = run_cli("preload", "4R^RR", *GEOM, "--path", src, "--output", out, "--plot", plot)
    assert status == 0, err
    assert "1 of 4 path rows are outside the workspace" in err
    rows = _rows(out)
    assert [r["valid"] for r in rows] == ["true", "true", "false", "true"]
    assert [r["reachable"] for r in rows] == ["true", "true", "false", "true"]
    assert rows[2]["preload_1"] == "nan" and abs(float(rows[3]["achieved_lndet"]) - 9.5) < 1e-8
    assert {"motor_leg1.base", "deflection_leg4.base", "jump", "jumped", "achieved_kxx"} <= set(rows[0])
    assert plot.stat().st_size > 1000


def test_preload_path_options(run_cli, tmp_path):
    src = tmp_path / "path.csv"
    _write_path(src, ["x", "y", "lndet"], [[0.0, 0.0, 9.5]])
    status, _, err = run_cli("preload", "4R^RR", "--path", src, "--target-lndet", "9")
    assert status == 2 and "--path gives the targets" in _one_error_line(err)
    status, _, err = run_cli("preload", "4R^RR", "--at", "0,0", "--target-lndet", "9", "--output", tmp_path / "o.csv")
    assert status == 2 and "go with --path" in _one_error_line(err)


def test_reach_picture_and_data(run_cli, tmp_path):
    png, data = tmp_path / "reach.png", tmp_path / "reach.csv"
    status, _, err = run_cli("reach", "4R^RR", *GEOM, "--at", "0.12,0.05", "--load", "2,-1", "--directions", "36",
                             "--output", png, "--data", data)
    assert status == 0, err
    rows = _rows(data)
    assert len(rows) == 36 and rows[0]["certified"] == "true"
    assert all(float(r["kdir_min"]) < float(r["kdir_max"]) for r in rows)
    assert png.stat().st_size > 1000


def test_reach_bad_input_leaves_no_file(run_cli, tmp_path):
    png = tmp_path / "reach.png"
    status, _, err = run_cli("reach", "4R^RR", "--at", "3,3", "--output", png)
    assert status == 2 and not png.exists()
    _one_error_line(err)
    status, _, err = run_cli("reach", "4R^RR", "--at", "0,0", "--output", tmp_path / "reach.txt")
    assert status == 2 and not list(tmp_path.iterdir())


def test_point_direction_adds_kdir(run_cli):
    status, out, err = run_cli("point", "4R^RR", "--at", "0.1,0", "--direction", "30", "--format", "json")
    assert status == 0, err
    kd = json.loads(out)["kdir"]
    assert kd["direction_deg"] == 30.0 and kd["min"] < kd["max"] and kd["certified"] is True
    status, _, err = run_cli("point", "4R^RR", "--at", "0.1,0", "--direction", "nan")
    assert status == 2 and "finite" in _one_error_line(err)


def test_map_kdir_range_with_data(run_cli, tmp_path):
    png, data = tmp_path / "m.png", tmp_path / "m.csv"
    status, _, err = run_cli("map", "3R^RR", "--quantity", "kdir-range", "--direction", "30", "--cells", "20",
                             "--output", png, "--data", data)
    assert status == 0, err
    rows = _rows(data)
    r = rows[len(rows) // 2]
    assert float(r["kdir-range"]) == pytest.approx(float(r["kdir_max"]) - float(r["kdir_min"]), rel=1e-12)
    status, _, err = run_cli("map", "3R^RR", "--quantity", "kdir-range", "--output", tmp_path / "n.png")
    assert status == 2 and "needs --direction" in _one_error_line(err)
    status, _, err = run_cli("map", "3R^RR", "--quantity", "sv", "--direction", "3", "--output", tmp_path / "n.png")
    assert status == 2 and "kdir-range only" in _one_error_line(err)
    assert not (tmp_path / "n.png").exists()


def test_preload_path_csv_motors_are_unwrapped_and_continuous(run_cli, tmp_path):
    # six rows of a circle around (0.02, 0) where the inverse kinematics' leg-4 base angle wraps by 2 pi
    s = np.linspace(28 / 60, 33 / 60, 6)
    a = 2 * np.pi * s
    src = tmp_path / "path.csv"
    _write_path(src, ["x", "y", "lndet"], np.c_[0.02 + 0.06 * np.cos(a), 0.06 * np.sin(a), 8.8 + 0.8 * np.sin(a)].tolist())
    out = tmp_path / "out.csv"
    status, _, err = run_cli("preload", "4R^RR", *GEOM, "--path", src, "--output", out)
    assert status == 0, err
    rows = _rows(out)
    motors = np.array([[float(r[f"motor_leg{k}.base"]) for k in range(1, 5)] for r in rows])
    assert np.max(np.abs(np.diff(motors, axis=0))) < 0.3
    assert [r["jumped"] for r in rows] == ["false"] * 6 and "jumps" not in err
    assert all(r["reachable"] == "true" for r in rows)


def test_preload_refuses_a_platform_in_one_line(run_cli, examples_dir):
    status, out, err = run_cli("preload", "--mechanism", str(examples_dir / "4RhRR-platform.toml"), "--at", "0,0",
                               "--target-lndet", "9")
    assert status == 2 and out == ""
    assert err.count("\n") == 1 and "defined for 2-DOF mechanisms only" in err


def test_reach_of_a_platform(run_cli, examples_dir, tmp_path):
    """k_d = d^T K_X d over translations at the pose's orientation, and the translational block's ellipses."""
    png, data = tmp_path / "reach.png", tmp_path / "reach.csv"
    status, out, err = run_cli("reach", "--mechanism", str(examples_dir / "4RhRR-platform.toml"), "--at",
                               "0.05,-0.03,10", "--directions", "36", "--output", str(png), "--data", str(data))
    assert status == 0, err
    rows = [r.split(",") for r in data.read_text().splitlines()[1:]]
    assert len(rows) == 36 and all(r[5] == "true" for r in rows)
    import vsmlab
    mech = vsmlab.load_mechanism(examples_dir / "4RhRR-platform.toml")
    cfg = vsmlab.configure(mech, [[0.05, -0.03, math.radians(10.0)]], (1,) * mech.n_legs)
    r = vsmlab.analysis.directional_range(cfg, "kdir", direction=float(rows[7][0]))
    assert float(rows[7][2]) == r.maximum.value[0] and float(rows[7][1]) == r.minimum.value[0]
    status, out, err = run_cli("reach", "--mechanism", str(examples_dir / "4RhRR-platform.toml"), "--at", "0,0",
                               "--output", str(png))
    assert status == 2 and "X,Y,PHI" in err
