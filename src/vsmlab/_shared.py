"""Small helpers shared by every layer of vsmlab, under public names.

This module sits at the bottom of the package, beside :mod:`vsmlab.errors`: it imports nothing else of
vsmlab, and nothing in it knows about the command line.
"""

from __future__ import annotations

import math
import sys
import time
from typing import Callable, Optional

__all__ = ["SOLUTION_SEPARATOR", "solution_text", "ProgressCallback", "TextProgress", "check_progress",
           "report_progress", "free_direction", "duration_text", "MAP_PERCENTILES", "ROBUST_SPAN", "robust_limits",
           "percentile_text", "clipped_label"]

#: The one text form of a kinematic solution, everywhere vsmlab writes one (tables in every format, CSV cells,
#: sweep keys, figure titles, the report, error messages): the entries joined by ``-``, leg 1 first,
#: ``1-2-1``.  JSON keeps lists.  :func:`vsmlab.model.parse_solution` reads it back, and every other form
#: (``1,2,1``, ``121``, ``[1, 2, 1]``).
SOLUTION_SEPARATOR = "-"

#: A progress callback: ``progress(done, total, what)`` is called with ``done = 0`` before the first unit of
#: work named ``what`` and after every unit, ``done = total`` last.
ProgressCallback = Callable[[int, int, str], None]


def solution_text(solution) -> str:
    """A kinematic solution as text, in vsmlab's one canonical form: ``1-2-1`` (see :data:`SOLUTION_SEPARATOR`).

    Parameters
    ----------
    solution : sequence of int, shape (n_legs,)
        Elbow of each leg, 1 or 2, leg 1 first.

    Returns
    -------
    str

    Examples
    --------
    >>> solution_text((1, 2, 1))
    '1-2-1'
    >>> solution_text([2, 2])
    '2-2'
    """
    return SOLUTION_SEPARATOR.join(str(int(s)) for s in solution)


class TextProgress:
    """The progress callback behind ``progress=True``: one line on stderr, only on a terminal, only after a second.

    ``\r{what}: {done}/{total}`` is rewritten in place and erased when the work is done.  (The command line
    draws tqdm bars instead; the library itself depends on no progress-bar package.)

    Parameters
    ----------
    delay : float, optional
        Seconds of work before the line first appears (default 1).
    stream : file, optional
        Default ``sys.stderr``.
    """

    def __init__(self, delay: float = 1.0, stream=None):
        self._delay = float(delay)
        self._stream = stream if stream is not None else sys.stderr
        self._start = {}
        self._shown = False

    def __call__(self, done: int, total: int, what: str) -> None:
        now = time.monotonic()
        start = self._start.setdefault(what, now)
        tty = getattr(self._stream, "isatty", lambda: False)()
        if done >= total:
            self._start.pop(what, None)
            if self._shown:
                self._stream.write("\r\x1b[K")
                self._stream.flush()
                self._shown = False
        elif tty and now - start >= self._delay:
            self._stream.write(f"\r{what}: {done}/{total}")
            self._stream.flush()
            self._shown = True


def check_progress(progress) -> Optional[ProgressCallback]:
    """Check a ``progress`` argument.

    Parameters
    ----------
    progress : callable, bool or None
        None or False for none; True for a :class:`TextProgress` line on stderr; or a callable
        ``progress(done, total, what)``.

    Returns
    -------
    callable or None

    Raises
    ------
    TypeError
        For anything else.
    """
    if progress is None or progress is False:
        return None
    if progress is True:
        return TextProgress()
    if not callable(progress):
        raise TypeError(f"progress must be None, True or a callable progress(done, total, what), got {progress!r}")
    return progress


def report_progress(progress: Optional[ProgressCallback], done: int, total: int, what: str) -> None:
    """Call ``progress(done, total, what)`` if a callback was given.

    Parameters
    ----------
    progress : callable or None
        As returned by :func:`check_progress`.
    done, total : int
        Units of work finished so far, and in all.
    what : str
        What the units are, e.g. ``"wssm cells"``.
    """
    if progress is not None:
        progress(int(done), int(total), what)


def free_direction(link_angles, prefer=None) -> float:
    """Bisector of the largest angular gap between the link directions at a joint (rad), where a drawing
    puts a joint's mark (the schematics and the explorer draw the same marks).

    With one link, the gap is the whole circle bar the link; the side closest to ``prefer`` (rad) is
    taken from the two perpendiculars.

    Parameters
    ----------
    link_angles : sequence of float
        Directions of the links at the joint, at least one.
    prefer : float, optional

    Returns
    -------
    float
    """
    a = sorted(float(t) % (2 * math.pi) for t in link_angles)
    if len(a) == 1:
        cands = [a[0] + math.pi / 2, a[0] - math.pi / 2]
        if prefer is None:
            return cands[0]
        return min(cands, key=lambda t: abs(math.remainder(t - prefer, 2 * math.pi)))
    gaps = [b - c for c, b in zip(a, a[1:] + [a[0] + 2 * math.pi])]
    k = max(range(len(gaps)), key=gaps.__getitem__)  # the first largest, as numpy.argmax
    return a[k] + gaps[k] / 2


def duration_text(seconds: float) -> str:
    """A duration as a person reads an estimate: whole seconds below 2 min, whole minutes below 2 h, else hours.

    Parameters
    ----------
    seconds : float

    Returns
    -------
    str

    Examples
    --------
    >>> duration_text(42.4), duration_text(600), duration_text(9000)
    ('42 s', '10 min', '2.5 h')
    """
    if seconds < 120:
        return f"{seconds:.0f} s"
    if seconds < 7200:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"


#: Percentiles of a map's values that bound its colour scale when a few points stretch it (a robust scale):
#: the tails beyond them get the colour of the pointed ends of the colour bar.
MAP_PERCENTILES = (1.0, 99.0)
#: The robust scale is used when the central :data:`MAP_PERCENTILES` span less than this fraction of the full
#: range of the values (otherwise the full range is shown and nothing is clipped).
ROBUST_SPAN = 0.8


def robust_limits(values, vmin: float | None = None, vmax: float | None = None, *, robust: bool = True):
    """Colour limits of a map: ``(vmin, vmax, extend, clipped)``.

    Given limits are kept; missing ones are the range of the finite values, or, with ``robust`` and when the
    central :data:`MAP_PERCENTILES` span less than :data:`ROBUST_SPAN` of that range, those percentiles.

    Parameters
    ----------
    values : array-like, shape (M,)
        The values (NaN and infinite ones are ignored).
    vmin, vmax : float, optional
    robust : bool, optional

    Returns
    -------
    vmin, vmax : float
    extend : {"neither", "min", "max", "both"}
        The colour bar's pointed ends: which tails lie beyond the limits.
    clipped : bool
        Whether the robust percentiles set the limits.
    """
    import numpy as np  # here: the bottom layer imports NumPy only where it is used

    values = np.asarray(values, dtype=float)
    finite = values[np.isfinite(values)]
    clipped = False
    if finite.size:
        lo_all, hi_all = float(np.min(finite)), float(np.max(finite))
        varies = hi_all - lo_all > 1e-6 * max(1.0, abs(hi_all))  # not constant up to round-off
        if robust and vmin is None and vmax is None and finite.size >= 20 and varies:
            lo, hi = (float(v) for v in np.percentile(finite, MAP_PERCENTILES))
            if hi > lo and hi - lo < ROBUST_SPAN * (hi_all - lo_all):
                vmin, vmax, clipped = lo, hi, True
        vmin = lo_all if vmin is None else vmin
        vmax = hi_all if vmax is None else vmax
        extend = {(False, False): "neither", (True, False): "min", (False, True): "max",
                  (True, True): "both"}[(bool(lo_all < vmin), bool(hi_all > vmax))]
    else:
        vmin, vmax = (0.0, 1.0) if vmin is None or vmax is None else (vmin, vmax)
        extend = "neither"
    return float(vmin), float(vmax), extend, clipped


def percentile_text() -> str:
    """The robust scale's percentiles in words: ``"1st-99th percentile"`` (:data:`MAP_PERCENTILES`)."""
    lo, hi = (f"{p:g}" for p in MAP_PERCENTILES)
    return f"{_ordinal(lo)}-{_ordinal(hi)} percentile"


def clipped_label(label: str) -> str:
    """A colour-bar label that says the scale is the robust one."""
    return f"{label}\n(colours clipped to the {percentile_text()})"


def _ordinal(n: str) -> str:
    """``"1"`` -> ``"1st"``, ``"99"`` -> ``"99th"``, ``"0.5"`` -> ``"0.5th"``."""
    if n.isdigit() and not 11 <= int(n) % 100 <= 13:
        return n + {"1": "st", "2": "nd", "3": "rd"}.get(n[-1], "th")
    return n + "th"
