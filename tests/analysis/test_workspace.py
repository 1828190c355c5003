"""The workspace grid of SPEC section 7: resolution bounds, the grid square, the kept points (reachable, forward
kinematics closes, condition filter), the area, a shared grid, mirror and rotation symmetry, empty workspaces."""

import functools
import math

import numpy as np
import pytest

from vsmlab._shared import solution_text

from vsmlab.analysis import (CONDITION_CUTOFF, DEFAULT_RESOLUTION, MAX_RESOLUTION, MIN_RESOLUTION, Grid, Workspace,
                             check_resolution, configure, grid_axes, leg_forward_kinematics, reachable_grid,
                             workspace)
from vsmlab.errors import EmptyWorkspaceError, InputError, ResolutionError
from vsmlab.model import DESIGN_IDS, PAPER_GEOMETRIES, SEA, Leg, Mechanism, design

N = 41  # grid points per axis in these tests: small and odd (the centre is a grid point)


@functools.lru_cache(maxsize=None)
def ws(design_id, solution, geometry="A", resolution=N):
    r, l, e = PAPER_GEOMETRIES[geometry]
    return workspace(design(design_id, r=r, l=l, e=e), solution, resolution)


# -- check_resolution ---------------------------------------------------------------------------------------
def test_resolution_bounds_constants():
    assert (MIN_RESOLUTION, MAX_RESOLUTION, DEFAULT_RESOLUTION) == (2, 4001, 201)


@pytest.mark.parametrize("value, expected", [(2, 2), (201, 201), (4001, 4001), (201.0, 201), ("301", 301),
                                             (np.int64(51), 51)])
def test_check_resolution_accepts(value, expected):
    out = check_resolution(value)
    assert out == expected and type(out) is int


@pytest.mark.parametrize("value", [1, 0, -3, True])
def test_check_resolution_too_small(value):
    with pytest.raises(ResolutionError, match=r"too small.*\[2, 4001\]"):
        check_resolution(value)


@pytest.mark.parametrize("value", [4002, 10**6])
def test_check_resolution_too_large(value):
    with pytest.raises(ResolutionError, match=r"GiB; the largest allowed is 4001") as info:
        check_resolution(value)
    assert f"{value * value:,} grid points" in str(info.value)


@pytest.mark.parametrize("value", [2.5, "abc", None, math.nan, math.inf, "20x"])
def test_check_resolution_not_an_integer(value):
    with pytest.raises(ResolutionError, match="must be an integer") as info:
        check_resolution(value)
    assert isinstance(info.value, InputError) and isinstance(info.value, ValueError)


@pytest.mark.parametrize("value", [1, 4002, 2.5])
def test_bad_resolution_reaches_every_entry_point(value):
    m = design("2R^R^R")
    for call in (lambda: grid_axes(m, value), lambda: reachable_grid(m, value),
                 lambda: workspace(m, (1, 1), value)):
        with pytest.raises(ResolutionError):
            call()


# -- grid_axes ----------------------------------------------------------------------------------------------
@pytest.mark.parametrize("design_id", DESIGN_IDS)
@pytest.mark.parametrize("geometry", ["A", "B"])
def test_grid_axes_paper_square(design_id, geometry):
    """SPEC section 7: for the paper's designs the grid is [-(e+r+l), e+r+l]^2, N points per axis."""
    r, l, e = PAPER_GEOMETRIES[geometry]
    h = e + r + l
    xs, ys = grid_axes(design(design_id, r=r, l=l, e=e), 51)
    for axis in (xs, ys):
        assert axis.shape == (51,)
        assert axis[0] == pytest.approx(-h, abs=1e-15) and axis[-1] == pytest.approx(h, abs=1e-15)
        np.testing.assert_allclose(np.diff(axis), 2 * h / 50, rtol=1e-12)
        np.testing.assert_allclose(axis, np.linspace(-h, h, 51), rtol=0, atol=1e-15)


def test_grid_axes_default_resolution():
    xs, ys = grid_axes(design("3R^RR"))
    assert xs.size == ys.size == 201
    assert xs[0] == pytest.approx(-1.25)


def test_grid_axes_off_centre_mechanism():
    """h = max_i(|B_i - c| + r_i + l_i) about the centroid c of the bases."""
    legs = (Leg((1.0, 0.0), 0.5, 0.3, SEA()), Leg((3.0, 0.0), 0.6, 0.4, SEA()), Leg((2.0, 2.0), 0.7, 0.2, SEA()))
    m = Mechanism(legs)
    c = np.array([2.0, 2.0 / 3.0])
    h = max(np.hypot(*(np.array(leg.base) - c)) + leg.r + leg.l for leg in legs)
    xs, ys = grid_axes(m, 11)
    np.testing.assert_allclose([xs[0], xs[-1]], [c[0] - h, c[0] + h], rtol=1e-14)
    np.testing.assert_allclose([ys[0], ys[-1]], [c[1] - h, c[1] + h], rtol=1e-14)
    # every leg's whole annulus fits in the square
    for leg in legs:
        assert leg.base[0] - leg.r - leg.l >= xs[0] - 1e-12 and leg.base[0] + leg.r + leg.l <= xs[-1] + 1e-12
        assert leg.base[1] - leg.r - leg.l >= ys[0] - 1e-12 and leg.base[1] + leg.r + leg.l <= ys[-1] + 1e-12


# -- the kept points ------------------------------------------------------------------------------------------
CASES = [(d, s, g) for d in DESIGN_IDS for g in ("A", "B") for s in design(d).solutions()[:2]]
CASE_IDS = [f"{d}-{''.join(map(str, s))}-{g}" for d, s, g in CASES]


@pytest.mark.parametrize("design_id, sol, geometry", CASES, ids=CASE_IDS)
def test_workspace_points_are_reachable_and_well_conditioned(design_id, sol, geometry):
    w = ws(design_id, sol, geometry)
    m = w.mechanism
    assert isinstance(w, Workspace)
    assert w.solution == sol and w.resolution == N
    assert w.n_points > 0
    cfg = w.config
    assert cfg.x.shape == (w.n_points, 2) and w.points is cfg.x
    # every leg reaches the point with its elbow solution: FK(IK(x)) = x and sign(phi) as the solution says
    for i, leg in enumerate(m.legs):
        x, _ = leg_forward_kinematics(leg.base, leg.r, leg.l, cfg.theta[:, i], cfg.phi[:, i])
        np.testing.assert_allclose(x, cfg.x, rtol=0, atol=1e-12)
        if sol[i] == 1:
            assert np.all(cfg.phi[:, i] >= 0) and np.all(cfg.phi[:, i] <= math.pi)
        else:
            assert np.all(cfg.phi[:, i] <= 0) and np.all(cfg.phi[:, i] >= -math.pi)
        d = np.hypot(*(cfg.x - np.asarray(leg.base)).T)
        assert np.all(d <= leg.r + leg.l + 1e-12) and np.all(d >= abs(leg.r - leg.l) - 1e-12)
    assert np.all(cfg.condition >= CONDITION_CUTOFF)
    assert np.all(cfg.valid)


@pytest.mark.parametrize("design_id, sol, geometry", CASES, ids=CASE_IDS)
def test_workspace_mask_is_the_valid_grid(design_id, sol, geometry):
    """The mask keeps exactly the grid points configure() calls valid, in row-major order."""
    w = ws(design_id, sol, geometry)
    X, Y = np.meshgrid(w.xs, w.ys)
    grid = np.stack([X.ravel(), Y.ravel()], axis=-1)
    full = configure(w.mechanism, grid, sol)
    np.testing.assert_array_equal(w.mask.ravel(), full.valid)
    assert w.mask.shape == (N, N)
    np.testing.assert_array_equal(w.points, grid[full.valid])
    iy, ix = np.nonzero(w.mask)
    np.testing.assert_array_equal(w.points, np.stack([w.xs[ix], w.ys[iy]], axis=-1))
    np.testing.assert_allclose(w.config.condition, full.condition[full.valid], rtol=1e-14)


@pytest.mark.parametrize("design_id, sol, geometry", CASES[::3], ids=CASE_IDS[::3])
def test_workspace_area(design_id, sol, geometry):
    w = ws(design_id, sol, geometry)
    r, l, e = PAPER_GEOMETRIES[geometry]
    cell = (2 * (e + r + l) / (N - 1)) ** 2
    assert w.cell_area == pytest.approx(cell, rel=1e-12)
    assert w.area == pytest.approx(w.n_points * cell, rel=1e-12)
    assert w.n_points == int(w.mask.sum())
    # the area does not exceed the area every leg can reach together (the smallest annulus)
    assert w.area <= math.pi * ((r + l) ** 2 - (r - l) ** 2) * 1.1


def test_workspace_area_converges():
    """The area of a finer grid differs by less than a cell boundary's worth."""
    a41 = ws("3R^RR", (1, 1, 1)).area
    a81 = ws("3R^RR", (1, 1, 1), resolution=81).area
    assert a41 > 0 and abs(a81 - a41) / a81 < 0.1


def test_condition_cutoff_filters():
    m = design("2R^R^R")
    loose = workspace(m, (1, 2), N, condition_cutoff=0.0)
    default = workspace(m, (1, 2), N)
    median = float(np.median(default.config.condition))
    strict = workspace(m, (1, 2), N, condition_cutoff=median)
    assert 0 < strict.n_points < default.n_points <= loose.n_points
    assert np.all(strict.mask <= default.mask) and np.all(default.mask <= loose.mask)
    assert np.all(strict.config.condition >= median)
    assert strict.n_points == int(np.sum(default.config.condition >= median))
    with pytest.raises(InputError, match="condition_cutoff"):
        workspace(m, (1, 2), N, condition_cutoff=1.5)


@pytest.mark.parametrize("design_id", ["R^R^R+R^RR", "3R^RR", "4R^RR"])
def test_shared_grid_gives_the_same_workspace(design_id):
    m = design(design_id)
    grid = reachable_grid(m, N)
    assert isinstance(grid, Grid)
    assert grid.points.shape == (N * N, 2) and grid.reachable.shape == (N * N,)
    np.testing.assert_array_equal(grid.legs.x, grid.points[grid.reachable])
    for sol in m.solutions():
        alone = workspace(m, sol, N)
        shared = workspace(m, sol, N, grid=grid)
        np.testing.assert_array_equal(shared.mask, alone.mask)
        np.testing.assert_array_equal(shared.points, alone.points)
        np.testing.assert_array_equal(shared.config.A, alone.config.A)
        np.testing.assert_array_equal(shared.config.condition, alone.config.condition)
        assert shared.area == alone.area
        # every kept point is reachable on the shared grid
        assert np.all(grid.reachable[shared.mask.ravel()])


def test_solution_forms_are_parsed():
    m = design("2R^R^R")
    a = workspace(m, "1,2", N)
    b = workspace(m, [1, 2], N)
    assert a.solution == b.solution == (1, 2)
    np.testing.assert_array_equal(a.mask, b.mask)


def test_to_grid_scatters_back():
    w = ws("3R^RR", (2, 1, 1))
    g = w.to_grid(w.config.condition)
    assert g.shape == (N, N)
    np.testing.assert_array_equal(np.isfinite(g), w.mask)
    np.testing.assert_array_equal(g[w.mask], w.config.condition)
    assert np.all(w.to_grid(np.ones((w.n_points, 3)), fill=0.0)[~w.mask] == 0.0)


# -- symmetry ---------------------------------------------------------------------------------------------
def cond_grid(design_id, sol, resolution=N):
    w = ws(design_id, sol, resolution=resolution)
    return w.mask, w.to_grid(w.config.condition)


def assert_same_map(a, b):
    (ma, ca), (mb, cb) = a, b
    np.testing.assert_array_equal(ma, mb)
    np.testing.assert_allclose(ca[ma], cb[mb], rtol=1e-10, atol=1e-14)


def flip_y(m):  # y -> -y: mask[iy, ix] -> mask[N-1-iy, ix]
    return m[0][::-1, :], m[1][::-1, :]


def flip_x(m):  # x -> -x
    return m[0][:, ::-1], m[1][:, ::-1]


@pytest.mark.parametrize("design_id", ["2R^R^R", "R^2RR+R^RR", "2R^2RR"])
def test_two_leg_mirror_about_the_x_axis(design_id):
    """Bases (-e, 0), (e, 0) lie on the x-axis: y -> -y keeps every base and flips every elbow,
    so solution (s1, s2) maps to (3 - s1, 3 - s2), e.g. (1, 2) <-> (2, 1)."""
    for s1, s2 in [(1, 2), (1, 1)]:
        assert_same_map(flip_y(cond_grid(design_id, (s1, s2))), cond_grid(design_id, (3 - s1, 3 - s2)))


def test_symmetric_two_leg_design_mirror_about_the_y_axis():
    """x -> -x swaps the bases of the two (equal) legs and flips the elbows: (s1, s2) -> (3 - s2, 3 - s1).
    So (1, 1) <-> (2, 2), while (1, 2) and (2, 1) are each symmetric about the y-axis."""
    d = "2R^R^R"
    assert_same_map(flip_x(cond_grid(d, (1, 1))), cond_grid(d, (2, 2)))
    assert_same_map(flip_x(cond_grid(d, (1, 2))), cond_grid(d, (1, 2)))
    assert_same_map(flip_x(cond_grid(d, (2, 1))), cond_grid(d, (2, 1)))
    # the maps of (1, 2) and (2, 1) are not the y-mirror of each other (their masks may coincide, the
    # condition index does not): the mirror that pairs them is the x-axis one
    (m12, c12), (m21, c21) = flip_x(cond_grid(d, (2, 1))), cond_grid(d, (1, 2))
    assert np.max(np.abs(c12[m12 & m21] - c21[m12 & m21])) > 1e-3


def test_unequal_legs_are_not_mirror_symmetric_about_the_y_axis():
    """R^R^R+R^RR: leg 1 has an actuated elbow, leg 2 does not; swapping them changes the mechanism."""
    d = "R^R^R+R^RR"
    assert_same_map(flip_y(cond_grid(d, (1, 2))), cond_grid(d, (2, 1)))
    (ma, ca), (mb, cb) = flip_x(cond_grid(d, (1, 1))), cond_grid(d, (2, 2))
    both = ma & mb
    assert np.max(np.abs(ca[both] - cb[both])) > 1e-3


def test_three_leg_mirror_about_the_y_axis():
    """Leg 1 at (0, e) is on the y-axis; x -> -x swaps legs 2 and 3 and flips every elbow."""
    d = "3R^RR"
    for s in design(d).solutions():
        image = (3 - s[0], 3 - s[2], 3 - s[1])
        assert_same_map(flip_x(cond_grid(d, s)), cond_grid(d, image))


def test_four_leg_rotation_by_a_quarter_turn():
    """Rotating by pi/2 moves leg i to the base of leg i + 1: solution (s1..s4) maps to (s4, s1, s2, s3).
    A quarter turn maps the square grid onto itself: (x, y) -> (-y, x)."""
    d = "4R^RR"
    for s in design(d).solutions():
        mask, cond = cond_grid(d, s)
        rot_mask = np.zeros_like(mask)
        rot_cond = np.full_like(cond, np.nan)
        iy, ix = np.nonzero(mask)
        rot_mask[ix, N - 1 - iy] = True
        rot_cond[ix, N - 1 - iy] = cond[iy, ix]
        assert_same_map((rot_mask, rot_cond), cond_grid(d, (s[3], s[0], s[1], s[2])))


def test_three_leg_rotation_by_a_third_turn():
    """Off the grid: rotate the kept points of (s1, s2, s3) by 2 pi / 3; they are valid poses of (s3, s1, s2)
    with the same condition index."""
    d = "3R^RR"
    c, s_ = math.cos(2 * math.pi / 3), math.sin(2 * math.pi / 3)
    R = np.array([[c, -s_], [s_, c]])
    for sol in design(d).solutions():
        w = ws(d, sol)
        cfg = configure(w.mechanism, w.points @ R.T, (sol[2], sol[0], sol[1]))
        np.testing.assert_allclose(cfg.condition, w.config.condition, rtol=1e-9, atol=1e-12)


# -- empty workspaces -----------------------------------------------------------------------------------------
def test_empty_workspace_when_legs_cannot_meet():
    m = design("2R^R^R", r=0.1, l=0.1, e=0.5)
    for sol in m.solutions():
        w = workspace(m, sol, N)
        assert w.n_points == 0 and w.area == 0.0
        assert w.points.shape == (0, 2)
        assert not w.mask.any()
        with pytest.raises(EmptyWorkspaceError) as info:
            w.require_points()
        msg = str(info.value)
        assert "empty" in msg and "2R^R^R" in msg and solution_text(sol) in msg
        assert "legs 1 and 2 can never meet" in msg


def test_empty_workspace_by_filter_says_so():
    """Legs that can meet, but a cut-off that no point passes: the message says the filter removed them."""
    m = design("R^R^R+R^RR")
    cmax = float(np.max(ws("R^R^R+R^RR", (2, 1)).config.condition))
    assert cmax < 0.99
    w = workspace(m, (2, 1), N, condition_cutoff=0.5 * (cmax + 1.0))
    assert w.n_points == 0
    with pytest.raises(EmptyWorkspaceError, match="condition filter"):
        w.require_points()


def test_require_points_returns_the_workspace():
    w = ws("2R^R^R", (1, 2))
    assert w.require_points() is w


def test_empty_workspace_error_is_a_computation_error():
    from vsmlab.errors import ComputationError
    assert issubclass(EmptyWorkspaceError, ComputationError)
    assert EmptyWorkspaceError.exit_status == 1


# -- the grid fitted to the workspace (pictures) ---------------------------------------------------------------
@pytest.mark.parametrize("design_id", DESIGN_IDS)
def test_fitted_grid_has_square_cells_over_the_bounding_box(design_id):
    from vsmlab.analysis import FIGURE_CELLS, workspace_fitted
    m = design(design_id)
    sol = (1,) * m.n_legs
    w = workspace_fitted(m, sol)
    assert w.fitted and isinstance(w, Workspace)
    dx, dy = np.diff(w.xs), np.diff(w.ys)
    np.testing.assert_allclose(dx, w.cell_size, rtol=1e-9)
    np.testing.assert_allclose(dy, w.cell_size, rtol=1e-9)  # square cells
    assert max(w.mask.shape) == FIGURE_CELLS + 1  # 300 cells along the longer side
    assert w.cell_area == pytest.approx(w.cell_size ** 2)
    # the box holds the whole workspace: every point of a fine paper grid lies inside it, and the fitted
    # workspace does not touch the edge of its own grid
    fine = workspace(m, sol, 401)
    assert np.all(fine.points >= [w.xs[0], w.ys[0]]) and np.all(fine.points <= [w.xs[-1], w.ys[-1]])
    assert not (w.mask[0].any() or w.mask[-1].any() or w.mask[:, 0].any() or w.mask[:, -1].any())
    # far more points than the paper grid, and the same area
    assert w.n_points > 8 * workspace(m, sol).n_points
    assert w.area == pytest.approx(workspace(m, sol, 801).area, rel=0.01)
    # the same filter: every kept point passes it, and the dropped reachable points fail it
    cfg = configure(m, w.points, sol)
    assert np.all(cfg.valid)
    dropped = np.column_stack([g.ravel() for g in np.meshgrid(w.xs, w.ys)])[w.filtered.ravel()]
    if dropped.size:
        bad = configure(m, dropped, sol)
        assert np.all(bad.leg_reachable) and np.all(bad.condition < CONDITION_CUTOFF)
    assert w.grid_text() == f"fitted grid, cell side {w.cell_size:.3g}"


def test_fitted_grid_cells_and_its_text():
    from vsmlab.analysis import check_cells, workspace_fitted
    m = design("3R^RR")
    w = workspace_fitted(m, (1, 1, 1), cells=50)
    assert max(w.mask.shape) == 51 and w.mask.shape == (w.ys.size, w.xs.size)
    assert ws("3R^RR", (1, 1, 1)).grid_text() == f"paper grid N={N}" and not ws("3R^RR", (1, 1, 1)).fitted
    assert check_cells(300) == 300 and check_cells(40.0) == 40
    for bad in (1, 0, -3, 2.5, "x", None, MAX_RESOLUTION):
        with pytest.raises(ResolutionError, match="cells"):
            check_cells(bad)
    with pytest.raises(ResolutionError):
        workspace_fitted(m, (1, 1, 1), cells=1)


def test_fitted_grid_of_an_empty_workspace():
    from vsmlab.analysis import fitted_grid, workspace_fitted
    m = design("2R^R^R", r=0.1, l=0.1, e=0.5)
    assert fitted_grid(m, (1, 1)) is None
    w = workspace_fitted(m, (1, 1))
    assert w.n_points == 0 and not w.fitted
    with pytest.raises(EmptyWorkspaceError, match="can never meet"):
        w.require_points()


def test_filtered_points_are_the_singular_curve_of_a_via_design():
    # R^2RR+R^RR (p = 2): A is square and singular on a curve through the workspace
    w = workspace(design("R^2RR+R^RR"), (1, 1), 201)
    assert w.reachable.shape == w.mask.shape and np.all(w.reachable[w.mask])
    np.testing.assert_array_equal(w.filtered, w.reachable & ~w.mask)
    assert w.filtered.sum() > 10
    old = Workspace(w.mechanism, w.solution, w.xs, w.ys, w.mask, w.config, w.cell_area)  # made without it
    assert not old.filtered.any() and not old.fitted
