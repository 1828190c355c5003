"""The numbers behind a map (``vsmlab map --data``): CSV or NPZ, written atomically.

Public names
------------
DATA_FORMATS      the file formats, by extension
STIFFNESS_COLUMNS the per-point columns written beside the quantity when the stiffness range is given
map_data_format   the format named by a file's extension, or OptionError
write_map_data    write the per-point values of a workspace map
float_text        a float as the shortest text that reads back to the same float
"""

from __future__ import annotations

import gzip

import numpy as np

from .._constants import POINT_CLASSES
from ..errors import InputError
from ._atomic import atomic_write
from ._paths import check_extension

__all__ = ["DATA_FORMATS", "STIFFNESS_COLUMNS", "PLATFORM_COLUMNS", "CERTIFICATE_COLUMNS", "ORIENTATION_COLUMNS",
           "map_data_format",
           "write_map_data", "write_orientation_data", "float_text", "grid_text"]

#: Columns of :func:`write_orientation_data`: per grid point that reaches some orientation, its position, the
#: ends and span (degrees) of the longest interval of reachable orientations, and their sampled measure.
ORIENTATION_COLUMNS = ("x", "y", "phi_lo_deg", "phi_hi_deg", "span_deg", "measure_deg")

#: Formats of :func:`write_map_data` (``vsmlab map --data``), by extension.
DATA_FORMATS = ("csv", "csv.gz", "npz")

#: Columns (CSV) and arrays (NPZ) that :func:`write_map_data` writes beside ``x, y`` and the quantity when it is
#: given the stiffness range: ``ln det K_x`` at the minimum and the maximum, the entries ``K_xx, K_xy, K_yy`` of
#: the symmetric ``K_x`` at the minimum and at the maximum, and the condition index ``1 / cond(A^T A)``.
STIFFNESS_COLUMNS = ("lndet_min", "lndet_max", "kxx_min", "kxy_min", "kyy_min", "kxx_max", "kxy_max", "kyy_max",
                     "condition")
#: For a platform (3x3 ``K_x``, SPEC section 12), the columns added after :data:`STIFFNESS_COLUMNS`: the
#: orientation (radians) and the entries of ``K_x`` that involve it, at the minimum and the maximum.
PLATFORM_COLUMNS = ("phi", "kxphi_min", "kyphi_min", "kphiphi_min", "kxphi_max", "kyphi_max", "kphiphi_max")
#: The per-point certificate, written last (issue 11): the bounds of the true minimum and maximum of
#: ``ln det K_x``, the larger of the two gaps (``sv`` is within it) and ``certified`` (``true`` or ``false`` in CSV,
#: as in the ``reach`` CSV; 1.0 or 0.0 in NPZ), and the point's class (issue 21: ``finite``, ``unbounded``,
#: ``unstable`` or ``infeasible`` in CSV; its code in :data:`~vsmlab.analysis.POINT_CLASSES` in NPZ).
CERTIFICATE_COLUMNS = ("lndet_min_bound", "lndet_max_bound", "gap", "certified", "point_class")


def float_text(value) -> str:
    """A float as the shortest text that reads back to the same float (Python's ``repr``).

    ``0.1`` stays ``0.1`` and ``1/3`` is ``0.3333333333333333``: every digit that is needed and none that is
    not (``%.17g`` would write ``0.10000000000000001``).  Non-finite values are ``nan``, ``inf`` and ``-inf``,
    which ``float()``, NumPy and pandas read.

    Parameters
    ----------
    value : float

    Returns
    -------
    str

    Examples
    --------
    >>> float_text(0.1), float_text(0.046887500000000276), float_text(float("-inf"))
    ('0.1', '0.046887500000000276', '-inf')
    """
    return repr(float(value))


def grid_text(values) -> list:
    """Grid coordinates as text, as the grid defines them: the shortest decimal within 2 ulps of each value.

    A grid point is ``x_0 + i h``; computed in floating point it can carry round-off, ``-0.024960000000000003``
    for the grid's ``-0.02496``, which this writes as ``-0.02496``.  A coordinate with no shorter decimal that
    near (``-0.6066666666666667``) is written exactly (:func:`float_text`).

    Parameters
    ----------
    values : array-like, shape (n,)
        Grid coordinates (the axis ``xs`` or ``ys`` of a grid: few distinct values).

    Returns
    -------
    list of str, length n

    Examples
    --------
    >>> grid_text([-0.024960000000000003, -0.6066666666666667, 0.0])
    ['-0.02496', '-0.6066666666666667', '0.0']
    """
    out = []
    for v in np.asarray(values, dtype=float).tolist():
        text = repr(v)
        if np.isfinite(v) and v != 0.0:
            tol = 2.0 * float(np.spacing(abs(v)))
            for k in range(1, 17):
                t = f"{v:.{k}g}"
                if abs(float(t) - v) <= tol:
                    text = repr(float(t))
                    break
        out.append(text)
    return out


def _point_text(axis, coordinates) -> list:
    """:func:`grid_text` of the grid points' coordinates along one axis (each distinct value once)."""
    axis = np.asarray(axis, dtype=float)
    coordinates = np.asarray(coordinates, dtype=float)
    texts = grid_text(axis)
    idx = np.clip(np.searchsorted(axis, coordinates), 0, axis.size - 1)
    idx = np.where((idx > 0) & (np.abs(axis[idx - 1] - coordinates) < np.abs(axis[idx] - coordinates)), idx - 1, idx)
    return [texts[i] if axis[i] == c else repr(float(c)) for i, c in zip(idx.tolist(), coordinates.tolist())]


def map_data_format(path) -> str:
    """The format that the extension of a map-data file names.

    Parameters
    ----------
    path : str or os.PathLike
        Where the numbers are to be written.

    Returns
    -------
    {"csv", "csv.gz", "npz"}
        One of :data:`DATA_FORMATS`; anything else raises :class:`~vsmlab.errors.OptionError`
        (:func:`check_extension`).
    """
    return check_extension(path, DATA_FORMATS, "map data")


def _stiffness_columns(ws, rng) -> dict:
    """The arrays of :data:`STIFFNESS_COLUMNS`, each of shape (M,), from a stiffness range at ``ws.points``
    (from a directional range: the minimum, the maximum, their certificates' bounds, and the condition index)."""
    m = ws.n_points
    if hasattr(rng, "quantity"):  # a DirectionalRange (a control quantity, issue 12)
        dof = ws.poses.shape[1]
        if np.shape(rng.x) != (m, dof) or not np.array_equal(rng.x, ws.poses):
            raise InputError(f"the directional range ({len(rng.x)} poses) is not that of the {m} points of the "
                             "workspace; pass the range that map_quantity returned")
        q = rng.quantity.replace("-", "_")
        cols = {f"{q}_min": rng.minimum.value, f"{q}_max": rng.maximum.value, f"{q}_min_bound": rng.minimum.bound,
                f"{q}_max_bound": rng.maximum.bound, "certified": rng.certified, "condition": ws.config.condition}
        if dof == 3:  # a platform's orientation, as the ln det columns carry it
            cols["phi"] = ws.poses[:, 2]
        return {k: np.asarray(v, dtype=float) for k, v in cols.items()}
    lo, hi = rng.minimum, rng.maximum
    dof = ws.poses.shape[1]
    if (np.shape(lo.lndet) != (m,) or np.shape(rng.x) != (m, dof) or not np.array_equal(rng.x, ws.poses)
            or tuple(rng.solution) != tuple(ws.solution)):
        raise InputError(f"the stiffness range (solution {tuple(rng.solution)}, {len(rng.x)} poses) is not that of "
                         f"the {m} points of the workspace (solution {tuple(ws.solution)}); pass the range that "
                         "map_quantity returned")
    cols = {"lndet_min": lo.lndet, "lndet_max": hi.lndet}
    for name, ext in (("min", lo), ("max", hi)):
        K = np.asarray(ext.K, dtype=float)
        cols[f"kxx_{name}"], cols[f"kxy_{name}"], cols[f"kyy_{name}"] = K[:, 0, 0], K[:, 0, 1], K[:, 1, 1]
    cols = {k: cols[k] for k in STIFFNESS_COLUMNS[:-1]}
    cols["condition"] = ws.config.condition
    if dof == 3:
        cols["phi"] = ws.poses[:, 2]
        for name, ext in (("min", lo), ("max", hi)):
            K = np.asarray(ext.K, dtype=float)
            cols[f"kxphi_{name}"], cols[f"kyphi_{name}"], cols[f"kphiphi_{name}"] = K[:, 0, 2], K[:, 1, 2], K[:, 2, 2]
    cols["lndet_min_bound"], cols["lndet_max_bound"] = lo.bound, hi.bound
    cols["gap"] = rng.gap
    cols["certified"] = rng.certified
    cols = {k: np.asarray(v, dtype=float) for k, v in cols.items()}
    # each point's class (issue 21): finite, unbounded, unstable or infeasible (codes of POINT_CLASSES)
    cols["point_class"] = np.asarray(rng.point_class, dtype=np.int8)
    return cols


def write_map_data(path, ws, values, quantity: str, rng=None):
    """Write the numbers behind a map, atomically.

    ``.csv``: a header ``x,y,<quantity>`` and one row per workspace point; with ``rng`` also the columns of
    :data:`STIFFNESS_COLUMNS` (``lndet_min, lndet_max, kxx_min, kxy_min, kyy_min, kxx_max, kxy_max, kyy_max,
    condition``; a column only once when it is the quantity: ``lndet-max`` is ``lndet_max``), and for a platform
    those of
    :data:`PLATFORM_COLUMNS` (``phi`` and the entries of the 3x3 ``K_x`` with ``phi``), and last the per-point
    certificate, :data:`CERTIFICATE_COLUMNS` (``lndet_min_bound, lndet_max_bound, gap, certified``; ``certified``
    is ``true`` or ``false``).  ``x, y`` are the grid coordinates as the grid defines them
    (:func:`grid_text`: ``-0.02496``, not ``-0.024960000000000003``, within 2 ulps); every other number is the
    shortest text that reads back to the same float (:func:`float_text`): ``nan`` where a value is undefined (infeasible),
    ``-inf`` where ``K_x`` is not positive definite (and ``inf`` for its ``sv``).  ``.csv.gz``: the same text,
    gzip-compressed (about a third of the size; ``gzip.open`` and ``pandas.read_csv`` read it).
    ``.npz`` (compressed; :func:`numpy.load` reads it): arrays ``x``, ``y``, ``value`` (shape (M,)), the grid axes
    ``xs``, ``ys``, ``mask``
    (``mask[iy, ix]``), ``solution`` and ``quantity``; with ``rng`` also the arrays of
    :data:`STIFFNESS_COLUMNS`, shape (M,).

    Parameters
    ----------
    path : str or os.PathLike
        Ends in ``.csv``, ``.csv.gz`` or ``.npz`` (:func:`map_data_format`).
    ws : Workspace
        The workspace of the map: ``ws.points`` has shape (M, 2), ``ws.xs`` and ``ws.ys`` the grid axes,
        ``ws.mask`` shape ``(ys.size, xs.size)``.
    values : array-like, shape (M,)
        One value per workspace point, aligned with ``ws.points``.
    quantity : str
        Name of the quantity (the CSV header's third column).
    rng : StiffnessRange, optional
        The stiffness range at ``ws.points`` (the fourth result of :func:`vsmlab.analysis.map_quantity`): adds
        the columns of :data:`STIFFNESS_COLUMNS`.

    Raises
    ------
    OptionError
        For an extension other than .csv or .npz, or a folder that does not exist.
    InputError
        If ``values`` or ``rng`` do not have one entry per workspace point.

    Examples
    --------
    >>> import os, tempfile
    >>> import vsmlab
    >>> from vsmlab.analysis import map_quantity
    >>> ws, values, _, rng = map_quantity(vsmlab.design("3R^RR"), (1, 1, 1), "sv", resolution=11)
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     path = os.path.join(folder, "sv.csv")
    ...     write_map_data(path, ws, values, "sv", rng)
    ...     with open(path) as fh:
    ...         print(fh.readline().strip())
    x,y,sv,lndet_min,lndet_max,kxx_min,kxy_min,kyy_min,kxx_max,kxy_max,kyy_max,condition,lndet_min_bound,lndet_max_bound,gap,certified,point_class
    """
    fmt = map_data_format(path)
    values = np.asarray(values, dtype=float)
    pts = ws.points
    if values.shape != (ws.n_points,):
        raise InputError(f"values has shape {values.shape}; the workspace has {ws.n_points} points")
    extra = {} if rng is None else _stiffness_columns(ws, rng)
    if fmt in ("csv", "csv.gz"):
        # the quantity's column once: lndet-max is the column lndet_max, not a copy beside it
        same = {str(quantity), str(quantity).replace("-", "_")}
        csv_extra = {k: v for k, v in extra.items() if k not in same}
        names = ["x", "y", str(quantity), *csv_extra]
        columns = [_point_text(ws.xs, pts[:, 0]), _point_text(ws.ys, pts[:, 1]), values.tolist()]
        columns += [(["true" if b else "false" for b in v] if k == "certified"
                     else [POINT_CLASSES[c] for c in v] if k == "point_class" else v.tolist())
                    for k, v in csv_extra.items()]
        text = lambda v: v if isinstance(v, str) else float.__repr__(v)  # noqa: E731  float_text, fast
        lines = [",".join(names)]
        lines += [",".join(map(text, row)) for row in zip(*columns)]
        _write_text(path, "\n".join(lines) + "\n", fmt)
    else:
        with atomic_write(path, "wb") as fh:
            # compressed (zlib): 7.0 MB against 10.6 at the default 300 cells of 4R^RR, for 0.35 s more CPU
            np.savez_compressed(fh, x=pts[:, 0], y=pts[:, 1], value=values, xs=ws.xs, ys=ws.ys, mask=ws.mask,
                     solution=np.asarray(ws.solution), quantity=np.asarray(quantity), **extra)


def _write_text(path, text: str, fmt: str) -> None:
    """A CSV's text, atomically: plain, or gzip-compressed for ``.csv.gz`` (no file name or time in its header, so
    that the same numbers give the same bytes; ``gzip.open`` and pandas read it)."""
    if fmt == "csv.gz":
        with atomic_write(path, "wb") as fh:
            fh.write(gzip.compress(text.encode("ascii"), compresslevel=6, mtime=0))
    else:
        with atomic_write(path, "w") as fh:
            fh.write(text)


def write_orientation_data(path, om) -> None:
    """Write the numbers behind an orientation map (:func:`vsmlab.analysis.orientation_map`), atomically.

    ``.csv``: the columns of :data:`ORIENTATION_COLUMNS`, one row per grid point that reaches some
    orientation (shortest exact text per number; the degrees rounded to 1e-9), or gzip-compressed as ``.csv.gz``.
    ``.npz`` (compressed): those arrays and
    the grid axes ``xs``, ``ys``, the sampled orientations ``phis`` (radians) and ``count`` (reachable samples, shape
    ``(ys.size, xs.size)``).

    Parameters
    ----------
    path : str or os.PathLike
        Ends in ``.csv``, ``.csv.gz`` or ``.npz``.
    om : OrientationMap

    Raises
    ------
    OptionError
        For another extension.
    """
    fmt = map_data_format(path)
    keep = om.reachable
    iy, ix = np.nonzero(keep)
    # degrees rounded to 1e-9: the samples are whole multiples of 360 / S, up to the round-off of radians
    deg = lambda a: np.round(np.degrees(a), 9)  # noqa: E731
    cols = {"x": om.xs[ix], "y": om.ys[iy], "phi_lo_deg": deg(om.lo[keep]), "phi_hi_deg": deg(om.hi[keep]),
            "span_deg": deg(om.span[keep]), "measure_deg": deg(om.measure[keep])}
    if fmt in ("csv", "csv.gz"):
        gx, gy = grid_text(om.xs), grid_text(om.ys)
        text = [[gx[i] for i in ix.tolist()], [gy[i] for i in iy.tolist()]]
        text += [list(map(float.__repr__, cols[k].tolist())) for k in ORIENTATION_COLUMNS[2:]]
        lines = [",".join(ORIENTATION_COLUMNS)]
        lines += [",".join(row) for row in zip(*text)]
        _write_text(path, "\n".join(lines) + "\n", fmt)
    else:
        with atomic_write(path, "wb") as fh:
            np.savez_compressed(fh, xs=om.xs, ys=om.ys, phis=om.phis, count=om.count, solution=np.asarray(om.solution),
                                **cols)
