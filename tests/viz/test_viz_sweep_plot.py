"""Tests of vsmlab.viz._sweep_plot: the figure of a design sweep, from hand-made rows (no Dask)."""

import numpy as np
import pytest

from vsmlab.sweeps import SweepResult, SweepRow
from vsmlab.viz import plot_sweep, save_figure


def _result(rows):
    return SweepResult(tuple(rows), resolution=21, space="consistent", computed=len(rows), skipped=0, seconds=0.0)


@pytest.fixture(scope="module")
def result():
    rows = []
    for k, (r, l) in enumerate([(0.3, 0.2), (0.3, 0.5), (0.6, 0.2), (0.6, 0.5)]):
        rows.append(SweepRow("3R^RR", r, l, 0.5, (1, 1, 1), 1.0 + k, 40 + k, 0.1 * (4 - k)))
        rows.append(SweepRow("3R^RR", r, l, 0.5, (2, 1, 1), 0.5 + k if k != 1 else None, 10 * k, 0.05 * k))
        rows.append(SweepRow("2R^R^R", r, l, 0.5, (1, 1), 2.0 - 0.1 * k, 30, 0.2))
    return _result(rows)


def test_one_panel_per_design_and_a_pareto_panel(result):
    fig = plot_sweep(result)
    titles = [ax.get_title() for ax in fig.axes]
    assert titles[:3] == ["3R^RR", "2R^R^R", "Pareto front: wssm against area"]
    assert fig.axes[3].get_ylabel() == "wssm of the best solution"  # one shared colour bar
    assert fig._suptitle.get_text() == "sweep, N = 21, preload space consistent, e = 0.5"
    assert plot_sweep(result, title="mine")._suptitle.get_text() == "mine"


def test_design_panel_shows_the_best_solution_per_cell(result):
    ax = plot_sweep(result).axes[0]
    grid = np.ma.filled(ax.collections[0].get_array().astype(float), np.nan).reshape(2, 2)  # (l, r)
    # best over solutions: 1.0 (r=0.3, l=0.2), 2.0 (0.3, 0.5), 3.0 (0.6, 0.2), 4.0 (0.6, 0.5)
    np.testing.assert_allclose(grid, [[1.0, 3.0], [2.0, 4.0]])
    clim = ax.collections[0].get_clim()
    assert clim == (0.5, 4.0)  # one scale over every row of every design


def test_pareto_panel_follows_result_pareto(result):
    ax = plot_sweep(result).axes[2]
    fronts = {ln.get_label(): ln for ln in ax.lines}
    for d in result.designs():
        front = result.pareto(d)
        np.testing.assert_allclose(fronts[d].get_xdata(), [r.area for r in front])
        np.testing.assert_allclose(fronts[d].get_ydata(), [r.wssm for r in front])


@pytest.mark.filterwarnings("ignore:No artists with labels found")  # no row has a wssm: empty legend
def test_empty_sweep_rows_still_plot(tmp_path):
    fig = plot_sweep(_result([SweepRow("3R^RR", 0.3, 0.2, 0.5, (1, 1, 1), None, 0, 0.0)]))
    save_figure(fig, tmp_path / "s.png")
    assert (tmp_path / "s.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
