"""vsmlab._shared: the solution notation and the progress callbacks shared by every layer."""

from __future__ import annotations

import io

import numpy as np
import pytest

from vsmlab import design, stiffness_table
from vsmlab.model import parse_solution, solutions
from vsmlab._shared import TextProgress, check_progress, report_progress, solution_text


@pytest.mark.parametrize("solution, text", [((1, 2, 1), "1-2-1"), ([2, 2], "2-2"), ((1, 1, 2, 2), "1-1-2-2"),
                                            (np.array([2, 1]), "2-1"), ((1.0, 2.0), "1-2")])
def test_solution_text_is_the_one_dashed_form(solution, text):
    assert solution_text(solution) == text


@pytest.mark.parametrize("n_legs", [2, 3, 4])
def test_solution_text_reads_back(n_legs):
    """What vsmlab writes, parse_solution reads: the canonical form round-trips for every solution."""
    for sol in solutions(n_legs):
        assert parse_solution(solution_text(sol), n_legs) == sol


def test_solution_text_has_no_styles():
    """One canonical form: there is no style argument to choose another one."""
    with pytest.raises(TypeError):
        solution_text((1, 2), "compact")


def test_check_progress():
    assert check_progress(None) is None and check_progress(False) is None
    assert isinstance(check_progress(True), TextProgress)
    def callback(done, total, what):
        pass

    assert check_progress(callback) is callback
    with pytest.raises(TypeError, match="progress must be None, True or a callable"):
        check_progress(3)


class _Tty(io.StringIO):
    def isatty(self):
        return True


def test_text_progress_writes_only_on_a_terminal_and_erases_itself():
    tty, pipe = _Tty(), io.StringIO()
    for stream in (tty, pipe):
        bar = TextProgress(delay=0.0, stream=stream)
        for done in range(4):
            bar(done, 3, "cells")
    assert "cells: 2/3" in tty.getvalue() and tty.getvalue().endswith("\r\x1b[K")
    assert pipe.getvalue() == ""


def test_text_progress_waits_for_its_delay():
    tty = _Tty()
    bar = TextProgress(delay=3600.0, stream=tty)
    bar(0, 2, "rows")
    bar(1, 2, "rows")
    bar(2, 2, "rows")
    assert tty.getvalue() == ""


def test_report_progress_calls_back_and_accepts_none():
    calls = []
    report_progress(lambda *a: calls.append(a), 1, 2, "x")
    report_progress(None, 1, 2, "x")
    assert calls == [(1, 2, "x")]


@pytest.mark.parametrize("workers", [1, 2])
def test_stiffness_table_reports_every_group_of_cells_in_order(workers):
    # the solutions of a mechanism are computed in `workers` batches: progress counts the cells as each batch ends
    calls = []
    mech = design("3R^RR")
    stiffness_table(mechanisms={"a": mech}, resolution=15, progress=lambda *a: calls.append(a), workers=workers)
    assert calls[0] == (0, 8, "wssm cells") and calls[-1] == (8, 8, "wssm cells")
    assert [c[0] for c in calls] == ([0, 8] if workers == 1 else [0, 4, 8])


def test_free_direction_bisects_the_largest_gap():
    import math
    from vsmlab._shared import free_direction
    assert free_direction([0.0, math.pi / 2]) == pytest.approx(5 * math.pi / 4)
    assert free_direction([0.0], prefer=math.pi / 2) == pytest.approx(math.pi / 2)
    assert free_direction([0.0], prefer=-math.pi / 2) == pytest.approx(-math.pi / 2)
    assert free_direction([0.1, 2.0, 4.0]) == pytest.approx((4.0 + 0.1 + 2 * math.pi) / 2)
