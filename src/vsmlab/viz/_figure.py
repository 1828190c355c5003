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

import numpy as np
from matplotlib.figure import Figure

from ..errors import OptionError
from ..io import atomic_write, check_extension

__all__ = ["FIGURE_FORMATS", "figure_format", "save_figure", "figure_axes", "fit_title", "SAVE_METADATA"]

#: File formats of :func:`save_figure`, by extension.
FIGURE_FORMATS = ("png", "svg", "pdf")

#: Metadata per format: SVG and PDF without a date, so equal figures give equal files.
SAVE_METADATA = {"svg": {"Date": None}, "pdf": {"CreationDate": None, "ModDate": None}, "png": None}


def _root_figure(ax) -> Figure:
    """The top-level Figure of an axes (also when it sits in a SubFigure)."""
    try:
        return ax.get_figure(root=True)
    except TypeError:  # Matplotlib < 3.10
        fig = ax.figure
        while getattr(fig, "_parent", None) is not None:
            fig = fig._parent
        return fig


def figure_axes(ax, figsize):
    """``(figure, axes)``: a new constrained-layout figure of ``figsize`` with one axes if ``ax`` is None,
    else ``ax`` and its top-level figure."""
    if ax is None:
        fig = Figure(figsize=figsize, layout="constrained")
        return fig, fig.add_subplot()
    return _root_figure(ax), ax


def _cell_width(ax) -> float:
    """Width in pixels that a title of ``ax`` may take: the axes' cell of its grid (one column's share of
    the grid's extent, all of the figure's width under a layout engine), or its own width without a grid."""
    fig = ax.figure  # a Figure or a SubFigure
    width = float(fig.bbox.width)
    spec = ax.get_subplotspec() if hasattr(ax, "get_subplotspec") else None
    if spec is None:
        return 1.1 * float(ax.get_position().width) * width
    gs = spec.get_gridspec()
    if getattr(gs, "figure", None) is None or not hasattr(gs, "get_subplot_params"):  # a nested grid
        return 1.1 * float(spec.get_position(fig).width) * width
    if fig.get_layout_engine() is not None:
        extent = 1.0
    else:
        params = gs.get_subplot_params(fig)
        extent = params.right - params.left
    _, ncols = gs.get_geometry()
    span = spec.colspan.stop - spec.colspan.start
    return 0.94 * extent * width * span / ncols


def _text_width(renderer, text: str, size: float) -> float:
    """Width in pixels of one line of ``text`` at font ``size`` (mathtext if it has ``$...$``)."""
    from matplotlib.font_manager import FontProperties

    math = text.count("$") >= 2 and text.count("$") % 2 == 0
    return renderer.get_text_width_height_descent(text, FontProperties(size=size), ismath=math)[0]


def _chunks(line: str) -> list:
    """A line split after every ``", "`` outside ``$...$`` and brackets (the places a title may break)."""
    out, start, inside, depth = [], 0, False, 0
    for k, ch in enumerate(line):
        if ch == "$":
            inside = not inside
        elif ch in "([{":
            depth += 1
        elif ch in ")]}":
            depth = max(0, depth - 1)
        elif ch == "," and not inside and depth == 0 and line[k + 1:k + 2] == " ":
            out.append(line[start:k + 1])
            start = k + 2
    out.append(line[start:])
    return out


def fit_title(ax, text: str, fontsize: float = 10.0, min_fontsize: float = 7.0):
    """Set the title of ``ax`` so that it fits its grid cell: wrapped after commas, and in a smaller font
    (down to ``min_fontsize``) when wrapping into at most two more lines is not enough."""
    from matplotlib.backends.backend_agg import RendererAgg

    renderer = RendererAgg(1, 1, _root_figure(ax).dpi)
    avail = _cell_width(ax)
    given = text.split("\n")
    size, lines = fontsize, given
    for size in np.arange(fontsize, min_fontsize - 1e-9, -0.5):
        lines = []
        for line in given:
            current = ""
            for chunk in _chunks(line):
                trial = f"{current} {chunk}" if current else chunk
                if current and _text_width(renderer, trial, size) > avail:
                    lines.append(current)
                    current = chunk
                else:
                    current = trial
            lines.append(current)
        if len(lines) <= len(given) + 2 and all(_text_width(renderer, t, size) <= avail for t in lines):
            break
    ax.set_title("\n".join(lines), fontsize=float(size))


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
        fig.savefig(fh, format=fmt, dpi=float(dpi), metadata=SAVE_METADATA[fmt])
    return os.fspath(path)
