"""No silent slow run (issue 23): every command whose estimate exceeds the threshold says so before it starts,
and shows a progress bar on a terminal only.

The threshold is forced to 0 (``VSMLAB_SLOW_SECONDS``), so that small, fast runs print their estimate; the bars
appear at once (``BAR_DELAY`` 0) when stderr is a terminal, and never on a pipe.
"""

from __future__ import annotations

import io
import os
import sys

import pytest

from vsmlab.cli import main

NOTE = "vsmlab: note: "


class _Stream(io.StringIO):
    """A stderr that says whether it is a terminal."""

    def __init__(self, tty: bool):
        super().__init__()
        self._tty = tty

    def isatty(self) -> bool:
        return self._tty


def _run(monkeypatch, argv, *, tty: bool, threshold: str = "0"):
    """``(status, stderr)`` of ``vsmlab argv`` with stderr a terminal or a pipe, every estimate shown (over
    ``threshold`` seconds)."""
    from vsmlab.cli import _progress
    monkeypatch.setenv("VSMLAB_SLOW_SECONDS", threshold)
    monkeypatch.setattr(_progress, "BAR_DELAY", 0.0)
    err = _Stream(tty)
    monkeypatch.setattr(sys, "stderr", err)
    monkeypatch.setattr(sys, "stdout", io.StringIO())
    status = main([str(a) for a in argv])
    return status, err.getvalue()


def _control_map(tmp_path):
    return ["map", "4R^RR", "--geometry", "0.4,0.4,0.5", "--quantity", "kdir-range", "--direction", "30",
            "--cells", "6", "--output", tmp_path / "m.png"]


def _path_file(tmp_path):
    path = tmp_path / "path.csv"
    path.write_text("x,y,lndet\n0.0,0.02,9\n0.01,0.02,9\n")
    return path


COMMANDS = {
    "map of a control quantity": lambda t: _control_map(t),
    "map of sv": lambda t: ["map", "3R^RR", "--cells", "6", "--output", t / "m.png"],
    "table": lambda t: ["table", "--design", "3R^RR", "--resolution", "11"],
    "point --direction": lambda t: ["point", "4R^RR", "--at", "0.05,0.02", "--direction", "30"],
    "reach": lambda t: ["reach", "3R^RR", "--at", "0.05,0.02", "--directions", "4", "--output", t / "r.png"],
    "preload --path": lambda t: ["preload", "3R^RR", "--path", _path_file(t), "--output", t / "p.csv"],
    "sweep": lambda t: ["sweep", "3R^RR", "--r", "0.4,0.5", "--l", "0.25", "--resolution", "11", "--scheduler",
                        "serial", "--output", t / "s.csv", "--no-plot"],
}


@pytest.mark.parametrize("name", list(COMMANDS))
def test_every_long_command_states_its_estimate_first(monkeypatch, tmp_path, name):
    status, err = _run(monkeypatch, COMMANDS[name](tmp_path), tty=False)
    assert status == 0, err
    notes = [line for line in err.splitlines() if line.startswith(NOTE) and "expect about" in line]
    assert notes, err
    # before any output is written
    lines = err.splitlines()
    assert lines.index(notes[0]) < min([i for i, line in enumerate(lines) if line.startswith("wrote ")] or [len(lines)])


def test_the_control_map_names_its_quantity_and_its_cores(monkeypatch, tmp_path):
    # a control map shares its poses among one forked worker per core (directional_range's workers)
    _, err = _run(monkeypatch, _control_map(tmp_path), tty=False)
    note = next(line for line in err.splitlines() if "expect about" in line)
    assert note.startswith("vsmlab: note: this map takes the certified range of k_d over the preload at about ")
    cores = os.cpu_count() or 1
    assert note.endswith(f"on {cores} core{'s' if cores > 1 else ''}")


def test_below_the_threshold_nothing_is_said(monkeypatch, tmp_path):
    status, err = _run(monkeypatch, COMMANDS["table"](tmp_path), tty=False)
    assert status == 0 and "expect about" in err
    status, err = _run(monkeypatch, COMMANDS["table"](tmp_path), tty=False, threshold="1e9")
    assert status == 0 and err == ""


def test_a_bar_on_a_terminal_and_none_on_a_pipe(monkeypatch, tmp_path):
    status, err = _run(monkeypatch, _control_map(tmp_path), tty=True)
    assert status == 0 and "directional poses" in err  # tqdm's bar, named after the work
    status, err = _run(monkeypatch, _control_map(tmp_path), tty=False)
    assert status == 0 and "directional poses" not in err
    # on a pipe: the estimate and the file written, nothing else
    assert [line.split(":")[0] if line.startswith("vsmlab") else line.split(" ")[0] for line in err.splitlines()] \
        == ["vsmlab", "wrote"], err


def test_a_path_shows_its_rows_on_a_terminal(monkeypatch, tmp_path):
    status, err = _run(monkeypatch, COMMANDS["preload --path"](tmp_path), tty=True)
    assert status == 0 and "path rows" in err


def test_reach_shows_its_directions_on_a_terminal(monkeypatch, tmp_path):
    status, err = _run(monkeypatch, COMMANDS["reach"](tmp_path), tty=True)
    assert status == 0 and "directional poses" in err


def test_a_bad_threshold_is_the_default(monkeypatch):
    from vsmlab.cli._options import SLOW_SECONDS, slow_seconds
    for text in ("abc", "-1", "nan"):
        monkeypatch.setenv("VSMLAB_SLOW_SECONDS", text)
        assert slow_seconds() == SLOW_SECONDS
    monkeypatch.setenv("VSMLAB_SLOW_SECONDS", "2.5")
    assert slow_seconds() == 2.5
