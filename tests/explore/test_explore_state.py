"""The explorer's computations (``vsmlab.explore._state``, ``_drawing``, ``_downloads``) as plain functions:
the same numbers as the library, feasible preloads, and the command line's error messages."""

from __future__ import annotations

import json

import numpy as np
import pytest

import vsmlab
from vsmlab.analysis import configure, map_quantity, stiffness_range
from vsmlab.errors import EmptyWorkspaceError, LoadCapacityError, UnreachablePoseError
from vsmlab.explore import (FILE_DESIGN, canonical_basis, compute_map, compute_pose, download, DOWNLOADS, error_line,
                            explorer_mechanism, initial_pose, preload_ranges, quantities)
from vsmlab.explore._drawing import ellipse_outlines, ellipse_scale, mechanism_shapes
from vsmlab.io import load_mechanism
from vsmlab.model import scaled_mechanism

GEOMETRY_A = (0.5, 0.25, 0.5)


@pytest.mark.parametrize("grid, kwargs", [("fitted", {"cells": 100}), ("paper", {"resolution": 101})])
def test_the_map_is_the_librarys(grid, kwargs):
    mech = explorer_mechanism("3R^RR", *GEOMETRY_A)
    mp = compute_map(mech, (1, 2, 1), "lndet-max", grid=grid, n=101)
    ws, values, _, _ = map_quantity(mech, (1, 2, 1), "lndet-max", **kwargs)
    np.testing.assert_array_equal(mp.values, values)
    np.testing.assert_array_equal(mp.ws.points, ws.points)
    assert mp.image.shape == ws.mask.shape and np.all(np.isnan(mp.image[~ws.mask]))
    assert mp.seconds > 0 and np.isclose(mp.mean, np.mean(values))
    # the image covers the grid cells: first cell's lower-left corner, width and height
    assert np.isclose(mp.x0 + mp.dw / (2 * ws.xs.size), ws.xs[0]) and np.isclose(mp.dw, ws.xs.size * ws.cell_size)


def test_every_library_quantity_is_offered():
    from vsmlab._constants import CONTROL_MAP_QUANTITIES
    assert quantities() == vsmlab.analysis.MAP_QUANTITIES + CONTROL_MAP_QUANTITIES
    assert set(quantities()) <= set(vsmlab.explore._state.QUANTITY_TEXT)


@pytest.mark.parametrize("design_id", vsmlab.DESIGN_IDS)
def test_the_pose_is_the_librarys_and_its_sliders_reach_both_extremes(design_id):
    mech = explorer_mechanism(design_id, *GEOMETRY_A)
    sol = (1,) * mech.n_legs
    x = initial_pose(mech, sol) + 0.02
    ps = compute_pose(mech, sol, x)
    rng = stiffness_range(configure(mech, [x], sol, strict=True))
    assert ps.lndet_min == rng.minimum.lndet[0] and ps.lndet_max == rng.maximum.lndet[0]
    assert ps.sv == rng.sv[0] and ps.condition == configure(mech, [x], sol).condition[0]
    # no preload and no co-contraction: the minimum (stiffening springs, no load)
    assert ps.lndet == pytest.approx(ps.lndet_min, abs=1e-12)
    top = compute_pose(mech, sol, x, preload=ps.preload_max, cocontraction=ps.cocontraction_max, reuse=ps)
    assert top.lndet == pytest.approx(ps.lndet_max, abs=1e-9)
    assert top.config is ps.config  # reused: only the preload's state was computed
    low = compute_pose(mech, sol, x, preload=ps.preload_min, cocontraction=ps.cocontraction_min)
    assert low.lndet == pytest.approx(ps.lndet_min, abs=1e-9)
    n = ps.numbers()
    assert n["lndet_max"] == ps.lndet_max and list(n["torque"]) == [c.label for c in mech.actuated]
    assert (n["r"], n["l"], n["e"]) == pytest.approx(GEOMETRY_A)


def test_a_load_and_a_preload_stay_in_the_feasible_set():
    mech = explorer_mechanism("4R^RR", *GEOMETRY_A)
    sol = (1, 1, 1, 1)
    ps = compute_pose(mech, sol, (0.05, -0.02), load=(1.0, -4.0), preload=(1e3, -1e3))
    assert np.all(np.abs(ps.torque) <= ps.caps * (1 + 1e-9))
    # asked far outside: moved onto the boundary of the feasible set
    assert np.max(np.abs(ps.torque) / ps.caps) == pytest.approx(1.0, abs=1e-9)
    assert np.allclose(vsmlab.analysis.net_force(ps.config.A, ps.torque[None])[0], [1.0, -4.0])
    rng = stiffness_range(ps.config, load=(1.0, -4.0))
    assert ps.lndet_min == rng.minimum.lndet[0] and ps.lndet_max == rng.maximum.lndet[0]
    assert rng.minimum.lndet[0] - 1e-9 <= ps.lndet <= rng.maximum.lndet[0] + 1e-9


def test_preload_ranges_are_the_feasible_sets_projection_and_slice():
    rng = np.random.default_rng(3)
    mech = explorer_mechanism("4R^RR", *GEOMETRY_A)
    ps = compute_pose(mech, (1, 1, 1, 1), (0.04, 0.07), load=(2.0, 1.0))
    B, t0, caps = ps.basis, ps.particular, ps.caps
    u, ranges = preload_ranges(B, t0, caps, [0.0, 0.0])
    (lo1, hi1), (lo2, hi2) = ranges
    # brute force: feasible samples never leave the projection; on the slice u1 = u[0] they fill the interval
    samples = rng.uniform(-80, 80, size=(200_000, 2))
    ok = np.all(np.abs(t0 + samples @ B.T) <= caps, axis=1)
    assert lo1 - 1e-9 <= samples[ok, 0].min() and samples[ok, 0].max() <= hi1 + 1e-9
    assert samples[ok, 0].min() - lo1 < 1.0 and hi1 - samples[ok, 0].max() < 1.0
    for s in (lo2, hi2, 0.5 * (lo2 + hi2)):
        assert np.all(np.abs(t0 + B @ np.array([u[0], s])) <= caps * (1 + 1e-9))
    for s in (lo2 - 1e-6 * (1 + abs(lo2)), hi2 + 1e-6 * (1 + abs(hi2))):
        assert not np.all(np.abs(t0 + B @ np.array([u[0], s])) <= caps)
    with pytest.raises(LoadCapacityError):
        preload_ranges(B, t0 + 10 * caps, caps, [0.0, 0.0])


def test_the_preload_basis_depends_on_the_space_only():
    rng = np.random.default_rng(0)
    for d in (1, 2, 3):
        N = np.linalg.qr(rng.normal(size=(5, d)))[0]
        Q = np.linalg.qr(rng.normal(size=(d, d)))[0]
        np.testing.assert_allclose(canonical_basis(N @ Q), canonical_basis(N), atol=1e-12)
        C = canonical_basis(N)
        np.testing.assert_allclose(C.T @ C, np.eye(d), atol=1e-12)
        np.testing.assert_allclose(C @ C.T, N @ N.T, atol=1e-12)
    assert canonical_basis(np.array([[-0.6], [0.8]]))[0, 0] > 0  # d = 1: raises the first joint's torque


def test_a_mechanism_file_is_scaled_by_factors(examples_dir):
    base = load_mechanism(examples_dir / "3RhRR.toml")
    assert explorer_mechanism(FILE_DESIGN, 1.0, 1.0, 1.0, base=base) is base
    scaled = explorer_mechanism(FILE_DESIGN, 1.2, 0.8, 1.1, base=base)
    assert scaled == scaled_mechanism(base, 1.2, 0.8, 1.1)


# --------------------------------------------------------------------------------------------------
# the messages are the command line's
# --------------------------------------------------------------------------------------------------
def _cli_error(run_cli, *argv) -> str:
    status, out, err = run_cli(*argv)
    assert status != 0, out
    return err.strip().splitlines()[-1]


def test_a_pose_outside_the_workspace_says_what_point_says(run_cli):
    mech = explorer_mechanism("3R^RR", *GEOMETRY_A)
    with pytest.raises(UnreachablePoseError) as exc:
        compute_pose(mech, (1, 1, 1), (0.6, 0.0))
    assert error_line(exc.value) == _cli_error(run_cli, "point", "3R^RR", "--at", "0.6,0")


def test_legs_that_never_meet_say_what_map_says(run_cli, tmp_path):
    mech = explorer_mechanism("3R^RR", 0.1, 0.1, 1.0)
    with pytest.raises(EmptyWorkspaceError) as exc:
        compute_map(mech, (1, 1, 1), "sv", n=101)
    assert error_line(exc.value) == _cli_error(run_cli, "map", "3R^RR", "--geometry", "0.1,0.1,1", "--cells", "100",
                                               "--output", tmp_path / "m.png")
    with pytest.raises(EmptyWorkspaceError) as exc:
        compute_map(mech, (1, 1, 1), "sv", grid="paper", n=101)
    assert error_line(exc.value) == _cli_error(run_cli, "map", "3R^RR", "--geometry", "0.1,0.1,1", "--resolution",
                                               "101", "--output", tmp_path / "m.png")


def test_a_load_beyond_the_springs_says_what_point_says(run_cli):
    mech = explorer_mechanism("3R^RR", *GEOMETRY_A)
    with pytest.raises(LoadCapacityError) as exc:
        compute_pose(mech, (1, 1, 1), (0.1, 0.0), load=(0.0, -200.0))
    assert error_line(exc.value) == _cli_error(run_cli, "point", "3R^RR", "--at", "0.1,0", "--load", "0,-200")


def test_an_internal_error_is_one_line():
    assert error_line(ZeroDivisionError("division by zero\nmore")) == \
        "vsmlab: internal error: ZeroDivisionError: division by zero"


# --------------------------------------------------------------------------------------------------
# drawing and downloads
# --------------------------------------------------------------------------------------------------
def test_the_drawing_has_a_mark_per_sea_and_two_per_via():
    for design_id, n_marks in (("3R^RR", 3), ("2R^2RR", 4), ("R^2RR+R^RR", 3), ("2R^R^R", 4)):
        mech = explorer_mechanism(design_id, *GEOMETRY_A)
        sol = (1,) * mech.n_legs
        shapes = mechanism_shapes(configure(mech, [initial_pose(mech, sol)], sol))
        assert len(shapes["arcs"][0]) == n_marks == len(shapes["heads"][0])
        assert len(shapes["links"][0]) == mech.n_legs and len(shapes["joints"][0]) == 2 * mech.n_legs
        # every link ends at the end-effector
        assert all(np.allclose([xs[-1], ys[-1]], shapes["ee"]) for xs, ys in zip(*shapes["links"]))


def test_ellipses_have_semi_axes_of_root_eigenvalues():
    K = np.array([[9.0, 0.0], [0.0, 4.0]])
    names, xs, ys, scale = ellipse_outlines({"a": K, "bad": np.full((2, 2), np.nan)}, (1.0, 2.0), 0.1, cap=10.0)
    assert names == ["a"] and scale == 0.1
    r = np.hypot(np.array(xs[0]) - 1.0, np.array(ys[0]) - 2.0)
    assert r.max() == pytest.approx(0.3) and r.min() == pytest.approx(0.2, rel=1e-2)
    assert ellipse_outlines({"a": K}, (0, 0), 0.1, cap=0.15)[3] == pytest.approx(0.05)  # shrunk to the cap
    assert ellipse_scale(np.tile(K, (5, 1, 1)), span=2.0, fill=0.1) == pytest.approx(0.2 / 3)


def test_downloads_are_the_command_lines_files(tmp_path):
    mech = explorer_mechanism("2R^R^R", *GEOMETRY_A)
    sol = (1, 2)
    mp = compute_map(mech, sol, "sv", n=51)
    ps = compute_pose(mech, sol, initial_pose(mech, sol))
    files = {k: download(k, mp, ps) for k in DOWNLOADS}
    assert files["figure-png"][2][:8] == b"\x89PNG\r\n\x1a\n" and files["figure-png"][1] == "image/png"
    assert files["figure-svg"][2].lstrip().startswith(b"<?xml")
    name, _, data = files["mechanism-toml"]
    (tmp_path / name).write_bytes(data)
    assert load_mechanism(tmp_path / name) == mech
    lines = files["map-csv"][2].decode().splitlines()
    assert lines[0].startswith("x,y,sv") and len(lines) == mp.ws.n_points + 1
    data = json.loads(files["pose-json"][2])
    assert data["lndet_max"] == ps.lndet_max and data["solution"] == "1-2" and data["map"]["quantity"] == "sv"
    rows = dict(line.split(",", 1) for line in files["pose-csv"][2].decode().splitlines()[1:])
    assert float(rows["lndet_max"]) == ps.lndet_max and float(rows["torque.leg1.base"]) == ps.torque[0]
    assert name == "2RhRhR_1-2.toml"


def test_a_via_under_a_load_reaches_both_extremes_with_its_co_contraction():
    mech = explorer_mechanism("R^2RR+R^RR", *GEOMETRY_A)
    sol = (1, 1)
    x = initial_pose(mech, sol)
    ps = compute_pose(mech, sol, x, load=(0.5, -1.0))
    assert ps.preload.size == 0 and ps.cocontraction.size == 1
    for lam, target in ((ps.cocontraction_max, ps.lndet_max), (ps.cocontraction_min, ps.lndet_min)):
        state = compute_pose(mech, sol, x, load=(0.5, -1.0), cocontraction=lam, reuse=ps)
        assert state.lndet == pytest.approx(target, abs=1e-6)
        assert np.all(np.abs(state.deflection) <= state.gamma_max + 1e-12)
        assert vsmlab.analysis.joint_torque(mech, state.deflection) == pytest.approx(state.torque, abs=1e-9)
