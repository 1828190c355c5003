"""Sweep CSV files: one row per design, geometry and kinematic solution, appended as rows finish.

The columns are :data:`CSV_COLUMNS`.  Geometry values are written to 10 significant digits (they are the key
that resuming compares), ``wssm`` and ``area`` exactly (``repr``), a solution as ``1-2-1``, an empty ``wssm``
where no point is averaged.  The last five columns count the workspace points (``points = infeasible + unstable
+ unbounded + averaged``) and give the worst certificate gap; a file of the earlier layout
(:data:`LEGACY_COLUMNS`, without them) is read with those cells empty, and rewritten in this layout when a
sweep resumes it.
"""

from __future__ import annotations

import csv
import io
import os
from dataclasses import dataclass, field

from .._shared import solution_text
from ..errors import FileFormatError, OptionError
from ._atomic import atomic_write

__all__ = ["CSV_COLUMNS", "LEGACY_COLUMNS", "SweepRow", "geometry_text", "read_sweep_csv", "write_sweep_csv",
           "open_sweep_output"]

#: Columns of a sweep CSV file of the earlier layout (no counts), still read.
LEGACY_COLUMNS = ("design", "r", "l", "e", "solution", "wssm", "points", "area", "seconds", "resolution", "space")
#: Columns of a sweep CSV file, in order.
CSV_COLUMNS = LEGACY_COLUMNS + ("infeasible", "unstable", "unbounded", "averaged", "gap")


def geometry_text(v: float) -> str:
    """A geometry value as written to the CSV and compared when resuming.

    Parameters
    ----------
    v : float
        A length or scale factor.

    Returns
    -------
    str
        ``v`` to 10 significant digits.
    """
    return f"{float(v):.10g}"


@dataclass(frozen=True)
class SweepRow:
    """One row of a sweep: a design, a geometry and a kinematic solution, with the numbers computed for them.

    Written by :meth:`csv_line` and :func:`write_sweep_csv`, read back by :func:`read_sweep_csv`.

    Attributes
    ----------
    design : str
        Design id or mechanism name.
    r, l, e : float
        Geometry (lengths for a paper design; scale factors for a user-defined mechanism).
    solution : tuple of int
    wssm : float or None
        None when the workspace of the solution is empty.
    points : int
        Workspace grid points.
    area : float
        Workspace area.
    seconds : float
        Compute time of the row on its worker.
    infeasible, unstable, unbounded, averaged : int or None
        The workspace points where the load cannot be held, where no preload gives a positive definite
        ``K_x``, where ``sv = inf``, and those averaged by ``wssm`` (None: read from a file of the earlier
        layout, which has no counts).
    gap : float or None
        The worst certificate gap of the averaged points.
    """

    design: str
    r: float
    l: float
    e: float
    solution: tuple
    wssm: float | None
    points: int
    area: float
    seconds: float = field(default=0.0, compare=False)
    infeasible: int | None = None
    unstable: int | None = None
    unbounded: int | None = None
    averaged: int | None = None
    gap: float | None = None

    @property
    def key(self) -> tuple:
        """``(design, r, l, e, solution)`` as compared when resuming (geometry to 10 significant digits)."""
        return (self.design, geometry_text(self.r), geometry_text(self.l), geometry_text(self.e), solution_text(self.solution))

    def csv_line(self, resolution: int, space: str) -> str:
        """The row as one CSV line (with its newline); floats are written exactly (``repr``).

        Parameters
        ----------
        resolution : int
            Grid points per axis of the sweep, written in every row.
        space : str
            Its preload space.

        Returns
        -------
        str
        """
        w = "" if self.wssm is None else repr(float(self.wssm))
        counts = ["" if v is None else int(v) for v in (self.infeasible, self.unstable, self.unbounded,
                                                         self.averaged)]
        buf = io.StringIO()
        csv.writer(buf, lineterminator="\n").writerow(
            [self.design, geometry_text(self.r), geometry_text(self.l), geometry_text(self.e), solution_text(self.solution), w, int(self.points),
             repr(float(self.area)), f"{self.seconds:.4f}", int(resolution), space, *counts,
             "" if self.gap is None else f"{float(self.gap):.3g}"])
        return buf.getvalue()


def read_sweep_csv(path) -> tuple:
    """Read a sweep CSV file.

    A last line without its newline (a run killed while writing it) is ignored.

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    rows : list of SweepRow
    settings : set of tuple
        The distinct ``(resolution, space)`` of the rows.

    Raises
    ------
    FileFormatError
        If the header is not that of a sweep file or a complete line is malformed.
    """
    path = os.fspath(path)
    try:
        with open(path, encoding="utf-8", newline="") as fh:
            text = fh.read()
    except OSError as exc:
        raise FileFormatError(f"cannot read sweep file {path!r}: {exc.strerror}") from None
    except UnicodeDecodeError:
        raise FileFormatError(f"{path}: not a sweep CSV file (not UTF-8 text)") from None
    lines = text.split("\n")
    if lines and lines[-1] != "":
        lines = lines[:-1]  # an unfinished last line
    lines = [ln for ln in lines if ln.strip()]
    if not lines:
        return [], set()
    header = tuple(c.strip() for c in next(csv.reader([lines[0]])))
    if header not in (CSV_COLUMNS, LEGACY_COLUMNS):
        raise FileFormatError(
            f"{path}: not a vsmlab sweep file: the header is {lines[0]!r}, expected {','.join(CSV_COLUMNS)!r}; "
            "give another output file")
    rows, settings = [], set()

    def opt(text, kind):
        return None if text == "" else kind(text)

    for i, cells in enumerate(csv.reader(io.StringIO("\n".join(lines[1:]))), start=2):
        if len(cells) != len(header):
            raise FileFormatError(f"{path}: line {i}: expected {len(header)} columns, got {len(cells)}")
        try:
            d, r, l, e, sol, w, pts, area, sec, res, space = cells[:len(LEGACY_COLUMNS)]
            more = cells[len(LEGACY_COLUMNS):] or [""] * 5
            counts = [opt(v, int) for v in more[:4]]
            rows.append(SweepRow(d, float(r), float(l), float(e), tuple(int(s) for s in sol.split("-")),
                                 None if w == "" else float(w), int(pts), float(area), float(sec), *counts,
                                 opt(more[4], float)))
            settings.add((int(res), space))
        except ValueError as exc:
            raise FileFormatError(f"{path}: line {i}: malformed sweep row ({exc})") from None
    return rows, settings


def write_sweep_csv(rows, path, resolution: int, space: str) -> None:
    """Write sweep rows to ``path`` atomically, with the header.

    Parameters
    ----------
    rows : sequence of SweepRow
    path : str or path-like
    resolution : int
    space : str
        The settings written in every row.
    """
    with atomic_write(path) as fh:
        fh.write(",".join(CSV_COLUMNS) + "\n")
        for row in rows:
            fh.write(row.csv_line(resolution, space))


def open_sweep_output(output, resolution: int, space: str) -> tuple:
    """Open a sweep CSV for appending, resuming what an earlier run wrote.

    Parameters
    ----------
    output : str
        The CSV file; created with its header if missing.
    resolution : int
    space : str
        The settings of this sweep; an existing file must hold rows of the same settings.

    Returns
    -------
    done : dict of tuple to SweepRow
        The rows already in the file, by :attr:`SweepRow.key`.
    fh : file
        The file, opened for appending (an unfinished last line left by a killed run is dropped first).

    Raises
    ------
    OptionError
        If the file holds rows of other settings, or its folder does not exist or is not writable.
    FileFormatError
        If the file is not a sweep CSV.
    """
    done = {}
    if os.path.exists(output):
        rows, settings = read_sweep_csv(output)
        other = settings - {(resolution, space)}
        if other:
            res, sp = sorted(other)[0]
            raise OptionError(
                f"{output} holds rows computed at resolution {res} with preload space {sp}; this sweep uses "
                f"resolution {resolution} with {space}: give another output file or the same settings")
        done = {row.key: row for row in rows}
        with open(output, encoding="utf-8", newline="") as fh:
            legacy = fh.readline().rstrip("\r\n") == ",".join(LEGACY_COLUMNS)
        if legacy:  # the earlier layout: rewritten with the count columns (empty for its rows), then appended to
            write_sweep_csv(rows, output, resolution, space)
        with open(output, "rb+") as fh:  # drop an unfinished last line left by a killed run
            data = fh.read()
            if data and not data.endswith(b"\n"):
                fh.truncate(data.rfind(b"\n") + 1)
    else:
        folder = os.path.dirname(os.path.abspath(output))
        if not os.path.isdir(folder):
            raise OptionError(f"cannot write {output!r}: folder {folder!r} does not exist")
    try:
        fh = open(output, "a", encoding="utf-8", newline="")
    except OSError as exc:
        raise OptionError(f"cannot write {output!r}: {exc.strerror}") from None
    if fh.tell() == 0:
        fh.write(",".join(CSV_COLUMNS) + "\n")
        fh.flush()
    return done, fh
