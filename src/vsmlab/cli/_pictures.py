"""The picture sub-commands of the ``vsmlab`` command line: ``vsmlab map`` and ``vsmlab draw``.

Both only parse options, call :mod:`vsmlab.plotting` and write files atomically (no maths here).  Every
option is checked before any computation, so a bad option fails fast and leaves no file behind.
"""

from __future__ import annotations

import io
import os
import sys

import numpy as np

from ._main import _add_mechanism_args, _mechanism_from_args, _solution_from_args, atomic_write, parse_pair
from ._main import DEFAULT_GEOMETRY, parse_geometry
from ..errors import OptionError
from ..analysis import PRELOAD_SPACES

__all__ = ["register", "DATA_FORMATS", "write_map_data"]

#: Formats of ``vsmlab map --data``, by extension.
DATA_FORMATS = ("csv", "npz")


def _data_format(path) -> str:
    ext = os.path.splitext(os.fspath(path))[1].lower().lstrip(".")
    if ext not in DATA_FORMATS:
        got = f"extension '.{ext}'" if ext else "no extension"
        raise OptionError(f"cannot write map data to {os.fspath(path)!r}: {got}; allowed: "
                          + ", ".join("." + f for f in DATA_FORMATS))
    return ext


def _check_folder(path, option):
    folder = os.path.dirname(os.path.abspath(os.fspath(path)))
    if not os.path.isdir(folder):
        raise OptionError(f"{option} {os.fspath(path)!r}: folder {folder!r} does not exist")


def write_map_data(path, ws, values, quantity: str):
    """Write the numbers behind a map, atomically.

    ``.csv``: a header ``x,y,<quantity>`` and one row per workspace point (17 significant digits, so the
    numbers read back exactly; ``nan`` where the quantity is undefined, ``-inf`` where ``K_x`` is singular).
    ``.npz``: arrays ``x``, ``y``, ``value`` (shape (M,)), the grid axes ``xs``, ``ys`` (shape (R,)), ``mask``
    (shape (R, R), ``mask[iy, ix]``), ``solution`` and ``quantity``.

    Parameters
    ----------
    path : str
    ws : Workspace
    values : ndarray, shape (M,)
    quantity : str
    """
    fmt = _data_format(path)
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


def _cmd_map(args):
    from ..viz import figure_format, map_quantity, map_title, plot_map, save_figure
    from ..analysis import check_resolution
    figure_format(args.output)
    _check_folder(args.output, "--output")
    if args.data:
        _data_format(args.data)
        _check_folder(args.data, "--data")
    check_resolution(args.resolution)
    mech = _mechanism_from_args(args)
    sol = _solution_from_args(args, mech)
    ws, values, label, rng = map_quantity(mech, sol, args.quantity, args.resolution, args.preload_space)
    title = map_title(mech, sol, args.quantity, values)
    if args.preload_space != "consistent":
        title += f" (preload space {args.preload_space})"
    fig = plot_map(ws, values, label=label, title=title, ellipses=rng if args.ellipses else None)
    save_figure(fig, args.output, dpi=args.dpi)
    print(f"wrote {args.output}", file=sys.stderr)
    if args.data:
        write_map_data(args.data, ws, values, args.quantity)
        print(f"wrote {args.data}", file=sys.stderr)
    return 0


def _cmd_draw(args):
    from ..viz import base_geometry_figure, design_overview, draw_mechanism, figure_format, save_figure
    mode = "overview" if args.overview else "base-geometry" if args.base_geometry else "mechanism"
    output = args.output or {"overview": "overview.png", "base-geometry": "base_geometry.png",
                             "mechanism": "mechanism.png"}[mode]
    figure_format(output)
    _check_folder(output, "--output")
    if mode != "mechanism":
        extra = [name for name, given in (("a design id", args.design), ("--mechanism", args.mechanism),
                                          ("--solution", args.solution), ("--at", args.at)) if given]
        if extra:
            raise OptionError(f"--{mode} draws a fixed sheet; do not give {' or '.join(extra)}")
        r, l, e = parse_geometry(args.geometry or DEFAULT_GEOMETRY)
        fig = design_overview(r=r, l=l, e=e) if mode == "overview" else base_geometry_figure(e=e)
    else:
        at = parse_pair(args.at, "--at") if args.at else None
        mech = _mechanism_from_args(args)
        sol = _solution_from_args(args, mech)
        fig = draw_mechanism(mech, sol, x=at)
    save_figure(fig, output, dpi=args.dpi)
    print(f"wrote {output}", file=sys.stderr)
    return 0


def register(sub):
    """Add the ``map`` and ``draw`` sub-commands to an argparse sub-parsers object."""
    from ..analysis import MAP_QUANTITIES as QUANTITIES  # not from plotting: Matplotlib is slow to import

    p = sub.add_parser("map", help="heat map of a stiffness quantity over the workspace (PNG, SVG or PDF)",
                       description="Heat map of a quantity over the workspace of one kinematic solution, with "
                       "the bases, the base circle and the workspace outline; optionally the min and max "
                       "stiffness ellipses on a coarse sub-grid, and the numbers behind the picture.")
    _add_mechanism_args(p)
    p.add_argument("--solution", metavar="S1,S2,...", help="kinematic solution, leg 1 first (default all 1)")
    p.add_argument("--quantity", choices=QUANTITIES, default="sv",
                   help="minimised or maximised ln det K_x, the stiffness variation sv (default), or the "
                   "condition index")
    p.add_argument("--resolution", type=int, default=201, metavar="N", help="grid points per axis (default 201)")
    p.add_argument("--preload-space", choices=PRELOAD_SPACES, default="consistent",
                   help="ker(A^T) (consistent, default) or the paper's ker(J)")
    p.add_argument("--ellipses", action="store_true",
                   help="overlay the stiffness ellipses of the min (white) and max (red) K_x")
    p.add_argument("--output", metavar="FILE", default="map.png",
                   help="picture file: .png, .svg or .pdf (default map.png)")
    p.add_argument("--data", metavar="FILE",
                   help="also write the numbers behind the picture: .csv (x,y,value per workspace point) or "
                   ".npz (also the grid axes and the mask)")
    p.add_argument("--dpi", type=int, default=150, help="resolution of PNG output (default 150)")
    p.set_defaults(func=_cmd_map)

    p = sub.add_parser("draw", help="schematic of a design at a pose; or --overview (all six), --base-geometry",
                       description="A schematic of a mechanism at a pose (SEA: single arrow, VIA: double "
                       "arrow, as in the paper's Figure 1); --overview draws all six designs, --base-geometry "
                       "the base layouts of the paper's Figure 3.")
    _add_mechanism_args(p)
    p.add_argument("--solution", metavar="S1,S2,...", help="kinematic solution, leg 1 first (default all 1)")
    p.add_argument("--at", metavar="X,Y",
                   help="end-effector position (default a well-conditioned pose near the workspace centre)")
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--overview", action="store_true", help="all six paper designs on one sheet (Figure 1)")
    mode.add_argument("--base-geometry", action="store_true",
                      help="bases on the circle of radius e for 2, 3 and 4 legs (Figure 3); e from --geometry")
    p.add_argument("--output", metavar="FILE",
                   help="picture file: .png, .svg or .pdf (default mechanism.png, overview.png or "
                   "base_geometry.png)")
    p.add_argument("--dpi", type=int, default=150, help="resolution of PNG output (default 150)")
    p.set_defaults(func=_cmd_draw)
