"""Spring laws as CSV files: two columns, deflection (rad) and torque.

One sample a line, sorted by strictly increasing deflection with strictly increasing torque; an optional header
line and ``#`` comment lines are skipped.  If only ``gamma >= 0`` is given the law is odd-extended
(:class:`~vsmlab.model.MeasuredSpring`).  Every problem is a :class:`~vsmlab.errors.FileFormatError` whose
message names the file and the line.
"""

from __future__ import annotations

import csv
import math
import os

import numpy as np

from ..errors import FileFormatError, VsmlabError
from ..model import MeasuredSpring, SpringLaw
from ._atomic import atomic_write

__all__ = ["load_spring_csv", "read_spring_csv", "write_spring_csv"]


def read_spring_csv(path) -> tuple:
    """Read the samples of a measured spring law from a CSV file.

    Parameters
    ----------
    path : str or path-like
        Two columns, deflection (rad) and torque; optional header line; ``#`` lines and blank lines skipped.

    Returns
    -------
    gamma, torque : ndarray, shape (m,)
        Samples in file order, deflection strictly increasing, torque strictly increasing.

    Raises
    ------
    FileFormatError
        If the file cannot be read, a line has not exactly two numbers, or the samples are not sorted by
        strictly increasing deflection, or the torque is not strictly increasing (non-monotone law).
    """
    path = os.fspath(path)
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            lines = list(csv.reader(fh))
    except OSError as exc:
        raise FileFormatError(f"cannot read spring CSV {path!r}: {exc.strerror}") from None
    except (UnicodeDecodeError, csv.Error) as exc:
        raise FileFormatError(f"{path}: not a text CSV file ({exc})") from None
    gamma, torque, line_no = [], [], []
    header_allowed = True
    for i, row in enumerate(lines, start=1):
        cells = [c.strip() for c in row]
        if not cells or all(c == "" for c in cells) or cells[0].startswith("#"):
            continue
        if len(cells) != 2:
            raise FileFormatError(
                f"{path}: line {i}: expected 2 columns (deflection, torque), got {len(cells)}: {','.join(row)!r}")
        try:
            g, t = float(cells[0]), float(cells[1])
        except ValueError:
            if header_allowed:  # the first non-comment line may be a header
                header_allowed = False
                continue
            raise FileFormatError(
                f"{path}: line {i}: expected two numbers (deflection, torque), got {','.join(row)!r}") from None
        header_allowed = False
        if not (math.isfinite(g) and math.isfinite(t)):
            raise FileFormatError(f"{path}: line {i}: deflection and torque must be finite, got {g!r}, {t!r}")
        if gamma and g <= gamma[-1]:
            raise FileFormatError(
                f"{path}: line {i}: deflection {g:g} is not greater than {gamma[-1]:g} on line {line_no[-1]}; "
                "rows must be sorted by strictly increasing deflection")
        if torque and t <= torque[-1]:
            raise FileFormatError(
                f"{path}: line {i}: the law is not monotone: torque {t:g} at deflection {g:g} is not greater "
                f"than {torque[-1]:g} at {gamma[-1]:g} (line {line_no[-1]}); a spring law must be strictly "
                "increasing")
        gamma.append(g)
        torque.append(t)
        line_no.append(i)
    if len(gamma) < 2:
        raise FileFormatError(f"{path}: expected at least 2 samples (deflection, torque), got {len(gamma)}")
    return np.array(gamma), np.array(torque)


def load_spring_csv(path, gamma_max: float | None = None) -> MeasuredSpring:
    """A :class:`~vsmlab.model.MeasuredSpring` from a CSV file of deflection and torque.

    Parameters
    ----------
    path : str or path-like
        See :func:`read_spring_csv`.
    gamma_max : float, optional
        Deflection bound; default the largest sampled ``|gamma|``.

    Returns
    -------
    MeasuredSpring
        With ``source`` the path, odd-extended if every sample has ``gamma >= 0``.

    Raises
    ------
    FileFormatError
        For an unreadable or malformed file, or samples that do not make a valid law (not odd, stiffness
        not positive, ``gamma_max`` beyond the samples, ...), naming the file.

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
    gamma, torque = read_spring_csv(path)
    try:
        return MeasuredSpring(gamma, torque, gamma_max, source=os.fspath(path))
    except VsmlabError as exc:
        raise FileFormatError(f"{os.fspath(path)}: not a valid spring law: {exc}") from None


def write_spring_csv(spring: SpringLaw, path, samples: int = 201) -> None:
    """Sample a law on ``[0, gamma_max]`` and write it as a spring CSV (header ``gamma,torque``).

    Parameters
    ----------
    spring : SpringLaw
        The law to sample.
    path : str or path-like
        The file to write; replaced if it exists (written atomically).
    samples : int, optional
        Number of equally spaced deflections, both ends included (default 201).

    Raises
    ------
    OptionError
        If the folder of ``path`` does not exist, ``path`` is a folder, or the file cannot be written.

    See Also
    --------
    load_spring_csv : Reads it back as a :class:`~vsmlab.model.MeasuredSpring`.
    """

    g = np.linspace(0.0, float(spring.gamma_max), int(samples))
    t = np.asarray(spring.torque(g), dtype=float)
    with atomic_write(path) as fh:
        fh.write(f"# {spring.describe()} sampled at {int(samples)} deflections on [0, gamma_max]\n")
        fh.write("gamma,torque\n")
        for a, b in zip(g, t):
            fh.write(f"{float(a)!r},{float(b)!r}\n")
