"""The numbers behind a map (``vsmlab map --data``): CSV or NPZ, written atomically.

Public names
------------
DATA_FORMATS     the file formats, by extension
map_data_format  the format named by a file's extension, or OptionError
write_map_data   write the per-point values of a workspace map
"""

from __future__ import annotations

import io

import numpy as np

from ._atomic import atomic_write
from ._paths import check_extension

__all__ = ["DATA_FORMATS", "map_data_format", "write_map_data"]

#: Formats of :func:`write_map_data` (``vsmlab map --data``), by extension.
DATA_FORMATS = ("csv", "npz")


def map_data_format(path) -> str:
    """The format that the extension of a map-data file names.

    Parameters
    ----------
    path : str or os.PathLike
        Where the numbers are to be written.

    Returns
    -------
    {"csv", "npz"}
        One of :data:`DATA_FORMATS`; anything else raises :class:`~vsmlab.errors.OptionError`
        (:func:`check_extension`).
    """
    return check_extension(path, DATA_FORMATS, "map data")


def write_map_data(path, ws, values, quantity: str):
    """Write the numbers behind a map, atomically.

    ``.csv``: a header ``x,y,<quantity>`` and one row per workspace point (17 significant digits, so the
    numbers read back exactly; ``nan`` where the quantity is undefined, ``-inf`` where ``K_x`` is singular).
    ``.npz``: arrays ``x``, ``y``, ``value`` (shape (M,)), the grid axes ``xs``, ``ys`` (shape (R,)), ``mask``
    (shape (R, R), ``mask[iy, ix]``), ``solution`` and ``quantity``.

    Parameters
    ----------
    path : str or os.PathLike
        Ends in ``.csv`` or ``.npz`` (:func:`map_data_format`).
    ws : Workspace
        The workspace of the map: ``ws.points`` has shape (M, 2), ``ws.xs`` and ``ws.ys`` shape (R,),
        ``ws.mask`` shape (R, R).
    values : array-like, shape (M,)
        One value per workspace point, aligned with ``ws.points``.
    quantity : str
        Name of the quantity (the CSV header's third column).

    Raises
    ------
    OptionError
        For an extension other than .csv or .npz, or a folder that does not exist.
    """
    fmt = map_data_format(path)
    values = np.asarray(values, dtype=float)
    pts = ws.points
    if fmt == "csv":
        buf = io.StringIO()
        np.savetxt(buf, np.column_stack([pts, values]), fmt="%.17g", delimiter=",", header=f"x,y,{quantity}",
                   comments="")
        with atomic_write(path, "w") as fh:
            fh.write(buf.getvalue())
    else:
        with atomic_write(path, "wb") as fh:
            np.savez(fh, x=pts[:, 0], y=pts[:, 1], value=values, xs=ws.xs, ys=ws.ys, mask=ws.mask,
                     solution=np.asarray(ws.solution), quantity=np.asarray(quantity))
