"""Progress bars of the command line: the library reports progress through a callback, the CLI draws tqdm bars."""

from __future__ import annotations

import sys

__all__ = ["TqdmProgress", "BAR_DELAY"]

#: Seconds of work before a bar appears (a test sets 0 to see one at once).
BAR_DELAY = 1.0


class TqdmProgress:
    """A ``progress(done, total, what)`` callback that draws one tqdm bar on stderr per kind of work.

    A bar appears only on a terminal and only once its work has run for ``delay`` seconds, so short runs and
    piped output stay quiet; it is removed when ``done`` reaches ``total``.

    Parameters
    ----------
    delay : float, optional
        Seconds before a bar is shown (default :data:`BAR_DELAY`, 1).
    """

    def __init__(self, *, delay: float | None = None):
        self._delay = float(BAR_DELAY if delay is None else delay)
        self._bars = {}

    def __call__(self, done: int, total: int, what: str) -> None:
        bar = self._bars.get(what)
        if bar is None:
            if not _is_terminal(sys.stderr):
                # tqdm would draw nothing (``disable=None``), but importing it and making its lock (a
                # multiprocessing semaphore) would cost a short command about a tenth of a second
                return
            from tqdm import tqdm
            unit = what.split()[-1].rstrip("s") if what.split() else "it"
            bar = tqdm(total=total, desc=what, unit=unit, disable=None, delay=self._delay, leave=False,
                       file=sys.stderr)
            self._bars[what] = bar
        bar.update(done - bar.n)
        if done >= total:
            self.close(what)

    def close(self, what: str | None = None) -> None:
        """Remove the bar of ``what`` (default: every bar)."""
        for key in ([what] if what is not None else list(self._bars)):
            bar = self._bars.pop(key, None)
            if bar is not None:
                bar.close()


def _is_terminal(stream) -> bool:
    """Whether tqdm would draw on ``stream`` with ``disable=None``: it draws unless the stream has an ``isatty``
    that says it is not a terminal."""
    isatty = getattr(stream, "isatty", None)
    return isatty is None or bool(isatty())
