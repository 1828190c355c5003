"""Spring laws as CSV files: two columns, deflection (rad) and torque (or three, with the stiffness).

One sample a line, sorted by strictly increasing deflection with strictly increasing torque; an optional header
line and ``#`` comment lines are skipped.  If only ``gamma >= 0`` is given the law is odd-extended
(:class:`~vsmlab.model.MeasuredSpring`).  A third column, the stiffness ``s'`` at each sample, makes the law the
cubic Hermite interpolant of values and slopes: the exact form of a fitted law (``vsmlab spring fit`` writes
it).  Noisy measurements (any order, not monotone) are read with ``fit=...`` and fitted
(:func:`~vsmlab.model.fit_spring`).  Every problem is a :class:`~vsmlab.errors.FileFormatError` whose message
names the file and the line.
"""

from __future__ import annotations

import csv
import math
import os

import numpy as np

from ..errors import FileFormatError, VsmlabError
from ..model import MeasuredSpring, SpringFit, SpringLaw, fit_spring
from ._atomic import atomic_write

__all__ = ["load_spring_csv", "read_spring_csv", "write_spring_csv", "fit_spring_csv"]

#: What the messages about non-monotone samples suggest.
_FIT_HINT = ("; to fit a monotone law to noisy measurements run 'vsmlab spring fit FILE.csv' or write "
             "fit = \"monotone\" in the mechanism file's spring table")


def read_spring_csv(path, *, measurements: bool = False, slopes: bool = False) -> tuple:
    """Read the samples of a measured spring law from a CSV file.

    Parameters
    ----------
    path : str or path-like
        Two columns, deflection (rad) and torque, or three with the stiffness; optional header line; ``#``
        lines and blank lines skipped.
    measurements : bool, optional
        Read raw measurements to fit: two columns, any order, torque not necessarily monotone.
    slopes : bool, optional
        Also return the third column (``None`` for a two-column file).

    Returns
    -------
    gamma, torque : ndarray, shape (m,)
        Samples in file order; unless ``measurements``, deflection strictly increasing, torque strictly
        increasing.
    stiffness : ndarray, shape (m,) or None
        Only with ``slopes``.

    Raises
    ------
    FileFormatError
        If the file cannot be read, a line has not two (or, for a law, three) numbers, lines differ in their
        number of columns, or (unless ``measurements``) the samples are not sorted by strictly increasing
        deflection or the torque is not strictly increasing (the message then points to the fit).
    """
    path = os.fspath(path)
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            lines = list(csv.reader(fh))
    except OSError as exc:
        raise FileFormatError(f"cannot read spring CSV {path!r}: {exc.strerror}") from None
    except (UnicodeDecodeError, csv.Error) as exc:
        raise FileFormatError(f"{path}: not a text CSV file ({exc})") from None
    gamma, torque, stiff, line_no = [], [], [], []
    header_allowed = True
    width = None
    for i, row in enumerate(lines, start=1):
        cells = [c.strip() for c in row]
        if not cells or all(c == "" for c in cells) or cells[0].startswith("#"):
            continue
        if len(cells) not in ((2,) if measurements else (2, 3)) or (width is not None and len(cells) != width):
            allowed = ("2 columns (deflection, torque)" if measurements else
                       "2 columns (deflection, torque) or 3 (deflection, torque, stiffness)")
            if width is not None:
                allowed = f"{width} columns, as the lines before"
            raise FileFormatError(
                f"{path}: line {i}: expected {allowed}, got {len(cells)}: {','.join(row)!r}")
        try:
            values = [float(c) for c in cells]
        except ValueError:
            if header_allowed:  # the first non-comment line may be a header
                header_allowed = False
                continue
            raise FileFormatError(
                f"{path}: line {i}: expected {'two' if len(cells) == 2 else 'three'} numbers (deflection, torque"
                f"{', stiffness' if len(cells) == 3 else ''}), got {','.join(row)!r}") from None
        header_allowed = False
        width = len(cells)
        g, t = values[0], values[1]
        if not all(math.isfinite(v) for v in values):
            raise FileFormatError(f"{path}: line {i}: every number must be finite, got {','.join(row)!r}")
        if not measurements and gamma and g <= gamma[-1]:
            raise FileFormatError(
                f"{path}: line {i}: deflection {g:g} is not greater than {gamma[-1]:g} on line {line_no[-1]}; "
                "rows must be sorted by strictly increasing deflection" + (_FIT_HINT if width == 2 else ""))
        if not measurements and torque and t <= torque[-1]:
            raise FileFormatError(
                f"{path}: line {i}: the law is not monotone: torque {t:g} at deflection {g:g} is not greater "
                f"than {torque[-1]:g} at {gamma[-1]:g} (line {line_no[-1]}); a spring law must be strictly "
                "increasing" + (_FIT_HINT if width == 2 else ""))
        gamma.append(g)
        torque.append(t)
        if width == 3:
            stiff.append(values[2])
        line_no.append(i)
    if len(gamma) < 2:
        raise FileFormatError(f"{path}: expected at least 2 samples (deflection, torque), got {len(gamma)}")
    if slopes:
        return np.array(gamma), np.array(torque), (np.array(stiff) if stiff else None)
    return np.array(gamma), np.array(torque)


def fit_spring_csv(path, *, stiffening: bool = False, pieces: int | None = None,
                   gamma_max: float | None = None) -> SpringFit:
    """Fit a monotone (or stiffening) law to the measurements in a CSV file (:func:`~vsmlab.model.fit_spring`).

    Parameters
    ----------
    path : str or path-like
        Two columns, deflection (rad) and torque, in any order (see :func:`read_spring_csv`).
    stiffening, pieces, gamma_max
        As for :func:`~vsmlab.model.fit_spring`.

    Returns
    -------
    SpringFit
        With the law's ``source`` the path.

    Raises
    ------
    FileFormatError
        For an unreadable or malformed file, or measurements the fit rejects, naming the file.
    """
    gamma, torque = read_spring_csv(path, measurements=True)
    try:
        return fit_spring(gamma, torque, stiffening=stiffening, pieces=pieces, gamma_max=gamma_max,
                          source=os.fspath(path))
    except VsmlabError as exc:
        raise FileFormatError(f"{os.fspath(path)}: cannot fit a spring law: {exc}") from None


def load_spring_csv(path, gamma_max: float | None = None, *, fit: str | None = None) -> MeasuredSpring:
    """A :class:`~vsmlab.model.MeasuredSpring` from a CSV file of deflection and torque.

    Parameters
    ----------
    path : str or path-like
        See :func:`read_spring_csv`.
    gamma_max : float, optional
        Deflection bound; default the largest sampled ``|gamma|``.
    fit : {None, "monotone", "stiffening"}, optional
        Read the file as measurements and return their fit (:func:`fit_spring_csv`) instead of
        interpolating them.

    Returns
    -------
    MeasuredSpring
        With ``source`` the path, odd-extended if every sample has ``gamma >= 0``.

    Raises
    ------
    FileFormatError
        For an unreadable or malformed file, or samples that do not make a valid law (not odd, stiffness
        not positive, ``gamma_max`` beyond the samples, ...), naming the file; an unknown ``fit``.

    See Also
    --------
    write_spring_csv : Writes such a file.

    Examples
    --------
    >>> import os, tempfile
    >>> import vsmlab
    >>> from vsmlab.io import load_spring_csv, write_spring_csv
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     path = os.path.join(folder, "bench.csv")
    ...     write_spring_csv(vsmlab.paper_spring(), path, samples=101)
    ...     law = load_spring_csv(path)
    >>> law.odd_extended, round(law.torque_max, 4), round(float(law.stiffness([0.0])[0]), 3)
    (True, 31.0063, 5.0)
    """
    if fit is not None:
        if fit not in ("monotone", "stiffening"):
            raise FileFormatError(f"fit = {fit!r}: allowed are 'monotone' (odd, strictly increasing) and "
                                  "'stiffening' (also a stiffness non-decreasing in |deflection|)")
        return fit_spring_csv(path, stiffening=fit == "stiffening", gamma_max=gamma_max).law
    gamma, torque, stiffness = read_spring_csv(path, slopes=True)
    try:
        return MeasuredSpring(gamma, torque, gamma_max, source=os.fspath(path),
                              stiffness_data=() if stiffness is None else stiffness)
    except VsmlabError as exc:
        raise FileFormatError(f"{os.fspath(path)}: not a valid spring law: {exc}") from None


def write_spring_csv(spring: SpringLaw, path, samples: int = 201, *, comment: str | None = None) -> None:
    """Sample a law on ``[0, gamma_max]`` and write it as a spring CSV (header ``gamma,torque``).

    A :class:`~vsmlab.model.MeasuredSpring` given by values and slopes (a fit) is written as its own samples
    with a third column ``stiffness``, which reads back as the same law (with ``gamma_max`` its last sample).

    Parameters
    ----------
    spring : SpringLaw
        The law to sample.
    path : str or path-like
        The file to write; replaced if it exists (written atomically).
    samples : int, optional
        Number of equally spaced deflections, both ends included (default 201); not used for a law given by
        values and slopes.
    comment : str, optional
        A line written after the first comment line (as ``# comment``).

    Raises
    ------
    OptionError
        If the folder of ``path`` does not exist, ``path`` is a folder, or the file cannot be written.

    See Also
    --------
    load_spring_csv : Reads it back as a :class:`~vsmlab.model.MeasuredSpring`.
    """

    exact = isinstance(spring, MeasuredSpring) and bool(spring.stiffness_data)
    if exact:
        g = np.asarray(spring.gamma_data, dtype=float)
        t = np.asarray(spring.torque_data, dtype=float)
        k = np.asarray(spring.stiffness_data, dtype=float)
    else:
        g = np.linspace(0.0, float(spring.gamma_max), int(samples))
        t = np.asarray(spring.torque(g), dtype=float)
    with atomic_write(path) as fh:
        if exact:
            fh.write(f"# {spring.describe()}: values and slopes of its cubic pieces (exact)\n")
        else:
            fh.write(f"# {spring.describe()} sampled at {int(samples)} deflections on [0, gamma_max]\n")
        if comment:
            fh.write("".join(f"# {line}\n" for line in str(comment).splitlines()))
        if exact:
            fh.write("gamma,torque,stiffness\n")
            for a, b, c in zip(g, t, k):
                fh.write(f"{float(a)!r},{float(b)!r},{float(c)!r}\n")
        else:
            fh.write("gamma,torque\n")
            for a, b in zip(g, t):
                fh.write(f"{float(a)!r},{float(b)!r}\n")
