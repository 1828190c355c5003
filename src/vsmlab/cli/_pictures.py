"""The picture sub-commands of the ``vsmlab`` command line: ``vsmlab map`` and ``vsmlab draw``.

Both only parse options, call :mod:`vsmlab.viz` and write files atomically (no maths here).  Every option, and
every output path (extension, folder, write permission), is checked before any computation, so a bad option
fails fast and leaves no file behind; a map's figure and data are written both or neither.
"""

from __future__ import annotations

import os
import sys

from ..errors import OptionError
from ._options import (DEFAULT_GEOMETRY_TEXT, add_design_args, add_direction_arg, add_dpi_arg, add_load_args,
                       add_platform_args, add_preload_space_arg, add_solution_arg, check_folder,
                       direction_from_args, load_from_args, mechanism_from_args, orientation_from_args, parse_at,
                       parse_geometry, solution_from_args, warn_if_slow)
from ._progress import TqdmProgress

__all__ = ["register"]

_check_folder = check_folder


#: Cells across the fitted grid of a map under a load (or with the geometric term), where every point costs
#: the certified branch and bound: 120 cells is about 10,000 points, a few seconds for 4R^RR under (0, -5),
#: where the default 300 cells would take several times longer (``make bench`` times the path per pose).
LOADED_CELLS = 120


def _cmd_map(args):
    from ..viz import figure_format, map_quantity, map_title, plot_map, save_figure
    from ..analysis import FIGURE_CELLS, check_cells, check_quantity, check_resolution, stiffness_range
    from ..io import atomic_group, map_data_format, write_map_data
    figure_format(args.output)
    _check_folder(args.output, "--output")
    if args.data:
        map_data_format(args.data)
        _check_folder(args.data, "--data")
    if args.resolution is not None:  # the paper's grid; by default a grid fitted to the workspace
        check_resolution(args.resolution)
    from .._constants import DIRECTION_QUANTITIES, QUANTITY_REGISTRY
    if QUANTITY_REGISTRY[args.quantity].group == "platform":  # the orientation map: its own grid and function
        return _orientation_map(args)
    direction = direction_from_args(args)
    quantity = QUANTITY_REGISTRY[check_quantity(args.quantity)]
    control = quantity.group == "control"
    if direction is not None and not quantity.direction:
        raise OptionError(f"--direction applies to --quantity {' or '.join(DIRECTION_QUANTITIES)} only, "
                          f"not to {args.quantity}")
    if quantity.direction and direction is None:
        raise OptionError(f"--quantity {args.quantity} needs --direction DEG (degrees from the x axis)")
    load = load_from_args(args, 3 if args.platform or args.mechanism else 2)
    loaded = load is not None or args.geometric_stiffness
    cells = check_cells(args.cells) if args.cells is not None else (LOADED_CELLS if loaded else FIGURE_CELLS)
    if loaded and args.cells is None and args.resolution is None:
        print(f"vsmlab: note: under a load (or with the geometric term) every point takes the certified branch and "
              f"bound, some 50 us or more each: the map uses a {LOADED_CELLS}-cell grid (give --cells or "
              "--resolution for another)", file=sys.stderr)
    mech = mechanism_from_args(args)
    if control and mech.platform is not None and not loaded and args.cells is None and args.resolution is None:
        cells = LOADED_CELLS
        print(f"vsmlab: note: a platform's control range takes its uncompiled branch and bound at every point, "
              f"milliseconds each: the map uses a {LOADED_CELLS}-cell grid (give --cells or --resolution for "
              "another)", file=sys.stderr)
    sol = solution_from_args(args, mech)
    orientation = orientation_from_args(args, [mech])
    # the certified branch and bound (a control quantity; ln det under a load, with the geometric term or a law
    # the exact path does not take) shares its poses among one forked worker per core: the same map for any
    # count; the exact path is one NumPy pass in this process
    from ..analysis import exact_path_applies
    exact = not control and exact_path_applies(mech, mech.null_dim, load, args.geometric_stiffness)[0]
    cores = 1 if exact else (os.cpu_count() or 1)
    extra = dict(load=load, geometric=args.geometric_stiffness, direction=direction, orientation=orientation,
                 progress=TqdmProgress(), workers=cores)
    from ..analysis import QUANTITY_BINDINGS
    warn_if_slow([(mech, 1)], args.resolution, load, args.geometric_stiffness, "this map",
                 quantity=QUANTITY_BINDINGS[quantity.name].argument,
                 cells=cells if args.resolution is None else None, cores=cores)
    if args.resolution is None:
        ws, values, label, rng = map_quantity(mech, sol, args.quantity, space=args.preload_space, cells=cells, **extra)
    else:
        ws, values, label, rng = map_quantity(mech, sol, args.quantity, args.resolution, args.preload_space, **extra)
    title = map_title(mech, sol, args.quantity, values, ws=ws)
    if direction is not None:
        title += f", direction {direction:g} deg"
    if args.preload_space != "consistent":
        title += f" (preload space {args.preload_space})"
    classes = None
    if loaded:
        import numpy as np  # here: the parser must not import NumPy (vsmlab --help stays fast)
        from ..analysis import StiffnessRange
        title += "\n" + ", ".join(([f"load ({', '.join(f'{v:g}' for v in load)})"] if load is not None else [])
                                  + (["geometric term"] if args.geometric_stiffness else []))
        if isinstance(rng, StiffnessRange):
            classes = rng.point_class
            counts = np.bincount(classes[classes >= 0], minlength=4)
            finite = classes == 0
            gap = float(np.max(rng.gap[finite])) if np.any(finite) else 0.0
            title += (f"; gap {gap:.1g}\n{counts[3]:,} infeasible, {counts[2]:,} unstable, {counts[1]:,} unbounded"
                      f" of {classes.size:,}")
            _warn_classes(counts)
        else:
            n_out = int(np.sum(~rng.feasible))
            title += f"; {n_out:,} points cannot hold the load"
    ellipses = rng if args.ellipses else None
    if control and args.ellipses:  # the ellipses of the ln det extremes, as on every map
        ellipses = stiffness_range(ws.config, space=args.preload_space, load=load, geometric=args.geometric_stiffness)
    fig = plot_map(ws, values, label=label, title=title, ellipses=ellipses, classes=classes)
    with atomic_group():  # the figure and the data: both or neither
        save_figure(fig, args.output, dpi=args.dpi)
        if args.data:
            write_map_data(args.data, ws, values, args.quantity, rng)
    _wrote(args.output, args.data)
    return 0


def _warn_classes(counts) -> None:
    """One line on stderr for the points of a map without a finite value (counts by class code)."""
    parts = [f"{counts[c]:,} {name}" for c, name in ((3, "infeasible (the load cannot be held)"),
                                                       (2, "unstable (no preload gives a positive definite K_x)"),
                                                       (1, "unbounded (K_x loses positive definiteness: sv = inf)"))
             if counts[c]]
    if parts:
        print(f"vsmlab: warning: of {int(counts.sum()):,} map points {', '.join(parts)}; drawn in their own colours",
              file=sys.stderr)


def _wrote(*paths):
    """``wrote PATH`` on stderr for every path given (after an :func:`~vsmlab.io.atomic_group` committed them)."""
    for path in paths:
        if path:
            print(f"wrote {path}", file=sys.stderr)


def _orientation_map(args):
    """``vsmlab map --quantity orientation-range``: the range of orientations a platform reaches (issue 15)."""
    from ..analysis import ORIENTATION_RESOLUTION, orientation_map
    from ..io import write_orientation_data
    from ..viz import plot_orientation_map, save_figure
    given = [name for name, value in (("--cells", args.cells), ("--load", args.load), ("--orientation", args.orientation),
                                      ("--direction", args.direction), ("--ellipses", args.ellipses),
                                      ("--geometric-stiffness", args.geometric_stiffness)) if value]
    if given:
        raise OptionError(f"--quantity orientation-range maps every orientation on the paper grid (--resolution N); "
                          f"{', '.join(given)} do not apply to it")
    mech = mechanism_from_args(args)
    sol = solution_from_args(args, mech)
    om = orientation_map(mech, sol, args.resolution or ORIENTATION_RESOLUTION)
    from ..io import atomic_group
    with atomic_group():  # the figure and the data: both or neither
        save_figure(plot_orientation_map(om), args.output, dpi=args.dpi)
        if args.data:
            write_orientation_data(args.data, om)
    _wrote(args.output, args.data)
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
                                          ("--solution", args.solution), ("--at", args.at),
                                          ("--platform", args.platform), ("--orientation", args.orientation),
                                          ("--characteristic-length", args.characteristic_length)) if given]
        if extra:
            raise OptionError(f"--{mode} draws a fixed sheet; do not give {' or '.join(extra)}")
        r, l, e = parse_geometry(args.geometry or DEFAULT_GEOMETRY_TEXT)
        fig = design_overview(r=r, l=l, e=e) if mode == "overview" else base_geometry_figure(e=e, r=r, l=l)
    else:
        mech = mechanism_from_args(args)
        sol = solution_from_args(args, mech)
        if args.at:
            if args.orientation is not None:
                raise OptionError("--orientation sets the default pose's orientation; --at X,Y,PHI has its own")
            at = parse_at(args.at, mech)[0]
        else:
            orientation = orientation_from_args(args, [mech])
            at = None
            if mech.platform is not None:
                from ..viz import well_conditioned_pose
                at = well_conditioned_pose(mech, sol, orientation=orientation)
        fig = draw_mechanism(mech, sol, x=at)
    save_figure(fig, output, dpi=args.dpi)
    print(f"wrote {output}", file=sys.stderr)
    return 0


def _picture_parser(sub, name: str, **texts):
    """A picture sub-command: one mechanism and solution (:func:`add_design_args`), and ``--dpi``."""
    p = sub.add_parser(name, **texts)
    add_design_args(p)
    add_solution_arg(p)
    add_dpi_arg(p)
    return p


def _add_picture_output(p, default, *, shown=None) -> None:
    """``--output FILE``, the picture a picture sub-command writes (.png, .svg or .pdf); the help names the default,
    or what ``shown`` says (the file the mode picks, where ``default`` is None)."""
    p.add_argument("--output", metavar="FILE", default=default,
                   help=f"picture file: .png, .svg or .pdf (default {shown or default})")


def register(sub):
    """Add the ``map`` and ``draw`` sub-commands to an argparse sub-parsers object."""
    from .._constants import QUANTITY_REGISTRY  # names only
    QUANTITIES = tuple(QUANTITY_REGISTRY)

    p = _picture_parser(sub, "map", help="heat map of a stiffness quantity over the workspace (PNG, SVG or PDF)",
                        description="Heat map of a quantity over the workspace of one kinematic solution, with "
                        "the bases, the base circle and the workspace outline; optionally the min and max "
                        "stiffness ellipses on a coarse sub-grid, and the numbers behind the picture.")
    p.add_argument("--quantity", choices=QUANTITIES, default="sv",
                   help="minimised or maximised ln det K_x, the stiffness variation sv (default), the "
                   "condition index, or the span over the preload (max - min, certified) of k_d along --direction "
                   "(kdir-range), of an eigenvalue of K_x or of the anisotropy lambda_max / lambda_min (these "
                   "four: 2-DOF only); for a platform, orientation-range: at each position the range of "
                   "orientations phi it reaches (paper grid, --resolution, default 101)")
    add_direction_arg(p, "for --quantity kdir-range: the direction of k_d = d^T K_x d")
    grid = p.add_mutually_exclusive_group()
    grid.add_argument("--resolution", type=int, metavar="N",
                      help="use the paper's grid of Table 1 instead, N points per axis over +-(e+r+l) (SPEC "
                      "section 7); default: a grid fitted to the workspace's bounding box, 300 square cells across "
                      "(the title says which grid)")
    grid.add_argument("--cells", type=int, metavar="C",
                      help="cells across the fitted grid (default 300; fewer is faster, the time grows with C^2)")
    add_preload_space_arg(p)
    p.add_argument("--ellipses", action="store_true",
                   help="overlay the stiffness ellipses of the min (white, dark outline) and max (red) K_x, with a "
                   "scale circle (the ellipse of K_x = k I) in the lower left corner")
    _add_picture_output(p, "map.png")
    p.add_argument("--data", metavar="FILE",
                   help="also write the numbers behind the picture: .csv, one row per workspace point with "
                   "x, y, the quantity, lndet_min, lndet_max, the entries kxx, kxy, kyy of K_x at the min and the "
                   "max, and the condition index (every number the shortest text that reads back exactly, x and y "
                   "as the grid defines them, certified true or false; some 24 MB at the default 300 cells); "
                   ".csv.gz, the same text gzip-compressed (about a third of it); or .npz, the same arrays and "
                   "the grid axes and the mask (binary, compressed, about 7 MB)")
    add_load_args(p)
    add_platform_args(p)
    p.set_defaults(func=_cmd_map)

    p = _picture_parser(sub, "draw", help="schematic of a design at a pose; or --overview (all six), --base-geometry",
                        description="A schematic of a mechanism at a pose (SEA: single arrow, VIA: double "
                        "arrow, as in the paper's Figure 1); --overview draws all six designs, --base-geometry "
                        "the base layouts of the paper's Figure 3.")
    p.add_argument("--at", metavar="X,Y",
                   help="end-effector position, for a platform X,Y,PHI with PHI in degrees (default a "
                   "well-conditioned pose near the workspace centre)")
    add_platform_args(p)
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--overview", action="store_true", help="all six paper designs on one sheet (Figure 1)")
    mode.add_argument("--base-geometry", action="store_true",
                      help="bases on the circle of radius e for 2, 3 and 4 legs (Figure 3), with a sketched leg "
                      "of links r and l; r, l, e from --geometry")
    _add_picture_output(p, None, shown="mechanism.png, overview.png or base_geometry.png")
    p.set_defaults(func=_cmd_draw)
