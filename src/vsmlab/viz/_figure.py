"""Figures and their files: the figure/axes helpers of every drawing, and the one writer of figure files.

Public names
------------
FIGURE_FORMATS  the file formats of :func:`save_figure`, by extension
figure_format   the format named by a file's extension, or OptionError (the one check of figure extensions)
save_figure     write a figure atomically as PNG, SVG or PDF (format from the extension)
"""

from __future__ import annotations

import math
import os

from matplotlib.figure import Figure

from ..errors import OptionError
from ..io import atomic_write, check_extension

__all__ = ["FIGURE_FORMATS", "figure_format", "save_figure"]

#: File formats of :func:`save_figure`, by extension.
FIGURE_FORMATS = ("png", "svg", "pdf")

#: Metadata per format: SVG and PDF without a date, so equal figures give equal files.
_METADATA = {"svg": {"Date": None}, "pdf": {"CreationDate": None, "ModDate": None}, "png": None}


def _root_figure(ax) -> Figure:
    """The top-level Figure of an axes (also when it sits in a SubFigure)."""
    try:
        return ax.get_figure(root=True)
    except TypeError:  # Matplotlib < 3.10
        fig = ax.figure
        while getattr(fig, "_parent", None) is not None:
            fig = fig._parent
        return fig


def _figure_axes(ax, figsize):
    """``(figure, axes)``: a new constrained-layout figure of ``figsize`` with one axes if ``ax`` is None,
    else ``ax`` and its top-level figure."""
    if ax is None:
        fig = Figure(figsize=figsize, layout="constrained")
        return fig, fig.add_subplot()
    return _root_figure(ax), ax


def figure_format(path) -> str:
    """The figure format named by a file's extension.

    Parameters
    ----------
    path : str or os.PathLike
        The figure file.

    Returns
    -------
    {"png", "svg", "pdf"}
        One of :data:`FIGURE_FORMATS`.

    Raises
    ------
    OptionError
        For another extension (see :func:`vsmlab.io.check_extension`), naming the allowed ones.
    """
    return check_extension(path, FIGURE_FORMATS, "a figure")


def save_figure(fig: Figure, path, dpi: int = 150):
    """Write a figure atomically; the format comes from the extension (.png, .svg or .pdf).

    The figure is rendered to a temporary file in the same folder, which is renamed to ``path`` only when
    complete, so a failure leaves no half-written file.  SVG and PDF carry no date, so equal figures give
    equal files.

    Parameters
    ----------
    fig : Figure
    path : str or os.PathLike
    dpi : int, optional
        Resolution of PNG output (and of rasterised parts of SVG/PDF), default 150.

    Returns
    -------
    str
        The path written.

    Raises
    ------
    OptionError
        For an extension other than .png, .svg, .pdf, a non-positive dpi, or a folder that does not exist.
    """
    fmt = figure_format(path)
    try:
        dpi_ok = float(dpi) > 0 and math.isfinite(float(dpi))
    except (TypeError, ValueError):
        dpi_ok = False
    if not dpi_ok:
        raise OptionError(f"dpi {dpi!r} must be a positive number")
    with atomic_write(path, "wb") as fh:
        fig.savefig(fh, format=fmt, dpi=float(dpi), metadata=_METADATA[fmt])
    return os.fspath(path)
