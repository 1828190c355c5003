"""The workspace a cost estimate computes is handed to the table that follows (issue 23), once and unchanged.

:func:`vsmlab.analysis._workspace.workspace_size` (what :func:`~vsmlab.analysis.certified.estimate_seconds`
counts with) keeps the workspace it computed for the first :func:`~vsmlab.analysis.workspace` call that asks for
it on the same grid at the default condition cutoff; every other call computes its own, as before.
"""

import threading

import numpy as np
import pytest

import vsmlab
from vsmlab.analysis import reachable_grid, stiffness_table, workspace
from vsmlab.analysis import _workspace as ws_module
from vsmlab.analysis._workspace import workspace_size
from vsmlab.analysis.certified import estimate_seconds


def _same_workspace(a, b) -> bool:
    """Every array of two workspaces equal, bit for bit (and the same grid and solution)."""
    arrays = ("xs", "ys", "mask", "reachable")
    config = ("x", "theta", "phi", "A", "condition", "valid", "leg_jacobian", "leg_inverse")
    return (a.solution == b.solution and a.cell_area == b.cell_area
            and all(np.array_equal(getattr(a, k), getattr(b, k)) for k in arrays)
            and all(np.array_equal(getattr(a.config, k), getattr(b.config, k)) for k in config))


def test_the_counted_workspace_goes_once_to_the_next_call_that_asks_for_it():
    mech = vsmlab.design("3R^RR")
    sol = (1, 1, 1)
    n = workspace_size(mech, sol, 41)
    fresh = ws_module._workspace_on_grid(mech, sol, reachable_grid(mech, 41), ws_module.CONDITION_CUTOFF)
    assert n == fresh.n_points > 0
    first = workspace(mech, sol, 41)  # the kept one
    second = workspace(mech, sol, 41)  # computed again: the kept one went to the first call
    assert first is not second
    assert _same_workspace(first, fresh) and _same_workspace(second, fresh)
    assert not any(key[0] == id(reachable_grid(mech, 41)) for key in ws_module._KEPT_WORKSPACES)


def test_only_the_same_grid_solution_and_default_cutoff_take_the_kept_workspace():
    mech = vsmlab.design("2R^R^R")
    workspace_size(mech, (1, 1), 41)
    other_solution = workspace(mech, (2, 1), 41)
    other_resolution = workspace(mech, (1, 1), 31)
    other_cutoff = workspace(mech, (1, 1), 41, condition_cutoff=1e-3)
    assert other_solution.solution == (2, 1) and other_resolution.resolution == 31
    assert other_cutoff.n_points <= workspace(mech, (1, 1), 41).n_points  # the last took the kept one
    assert not ws_module._KEPT_WORKSPACES or all(
        key[0] != id(reachable_grid(mech, 41)) for key in ws_module._KEPT_WORKSPACES)


def test_a_bad_cutoff_still_raises_with_a_workspace_kept():
    mech = vsmlab.design("3R^RR")
    workspace_size(mech, (1, 1, 1), 21)
    with pytest.raises(vsmlab.errors.InputError):
        workspace(mech, (1, 1, 1), 21, condition_cutoff=2.0)


def test_the_kept_workspaces_are_bounded():
    mechs = [vsmlab.design("4R^RR", r=0.5 + 0.01 * k) for k in range(ws_module._GRIDS_KEPT + 4)]
    for m in mechs:
        workspace_size(m, (1, 1, 1, 1), 21)
    assert len(ws_module._KEPT_WORKSPACES) <= ws_module._GRIDS_KEPT
    assert sum(w.n_points for _, w in ws_module._KEPT_WORKSPACES.values()) <= ws_module._KEPT_POINTS
    kept_grids = [g for _, g in ws_module._GRIDS.values()]
    assert all(any(ref() is g for g in kept_grids) for ref, _ in ws_module._KEPT_WORKSPACES.values())
    for m in mechs[:4]:  # their grids make room: the workspaces kept on the grids that go go with them
        reachable_grid(m, 21)
    kept_grids = [g for _, g in ws_module._GRIDS.values()]
    assert all(any(ref() is g for g in kept_grids) for ref, _ in ws_module._KEPT_WORKSPACES.values())
    for m in mechs:  # the kept ones taken, the others computed: the same workspaces
        assert workspace(m, (1, 1, 1, 1), 21).n_points == workspace(m, (1, 1, 1, 1), 21).n_points
    assert not any(any(w.mechanism is m for m in mechs) for _, w in ws_module._KEPT_WORKSPACES.values())


def test_an_estimate_then_a_table_gives_the_table_of_no_estimate():
    mechs = {d: vsmlab.design(d) for d in ("3R^RR", "R^R^R+R^RR")}
    plain = stiffness_table(mechanisms={d: vsmlab.design(d) for d in mechs}, resolution=31, workers=2)
    cost = estimate_seconds([(m, 2 ** m.n_legs) for m in mechs.values()], 31, None, False)
    after = stiffness_table(mechanisms=mechs, resolution=31, workers=2)
    assert cost.exact_poses == sum(workspace(m, (1,) * m.n_legs, 31).n_points * 2 ** m.n_legs
                                   for m in mechs.values())
    assert [(r.design, r.solution, r.wssm, r.points, r.area) for r in after.rows] == [
        (r.design, r.solution, r.wssm, r.points, r.area) for r in plain.rows]



def _count_a_workspace_of_a_mechanism_no_one_holds():
    """The kept workspace is then all that holds its mechanism."""
    workspace_size(vsmlab.design("3R^RR", r=0.47), (1, 1, 1), 21)


def test_a_mechanism_that_ends_with_its_dropped_workspace_forgets_its_grid_without_a_deadlock(monkeypatch):
    """A kept workspace dropped for room may hold the last reference to its mechanism, whose end takes the
    grids' lock to forget its grid: nothing is let go under the lock (a thread, joined, tells a deadlock)."""
    n = workspace(vsmlab.design("3R^RR", r=0.47), (1, 1, 1), 21).n_points
    monkeypatch.setattr(ws_module, "_KEPT_POINTS", n)  # room for that workspace alone
    other = vsmlab.design("4R^RR")
    forgotten = []

    def work():
        _count_a_workspace_of_a_mechanism_no_one_holds()
        kept = [w.mechanism for _, w in ws_module._KEPT_WORKSPACES.values()]
        alive = [m for m in kept if m.name == "3R^RR"]
        assert len(alive) == 1
        del kept, alive
        workspace_size(other, (1, 1, 1, 1), 21)  # the 3R^RR workspace goes for room, and its mechanism with it
        forgotten.append(all(ref() is not None for ref, _ in list(ws_module._GRIDS.values())))  # its grid too

    thread = threading.Thread(target=work, daemon=True)
    thread.start()
    thread.join(120)
    assert not thread.is_alive(), "the grids' lock deadlocked"
    assert forgotten == [True]
    assert not any(w.mechanism.name == "3R^RR" for _, w in ws_module._KEPT_WORKSPACES.values())
