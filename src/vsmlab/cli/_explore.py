"""``vsmlab explore``: start the interactive explorer (a local Bokeh server) and print its URL."""

from __future__ import annotations

from ..errors import OptionError
from ._options import (add_design_args, add_solution_arg, mechanism_from_args, parse_geometry, require_extra,
                       solution_from_args)

__all__ = ["register"]

#: The design the explorer opens without a design id: the paper's Figure 4 design.
DEFAULT_DESIGN = "4R^RR"


def _cmd_explore(args):
    require_extra("bokeh", command="explore", what="Bokeh", extra="explore")
    if not 0 <= args.port <= 65535:
        raise OptionError(f"--port {args.port} must be in [0, 65535] (0: any free port)")
    from .._constants import DEFAULT_GEOMETRY
    from ..explore import FILE_DESIGN, DEFAULT_N, quantities
    from ..explore import ExplorerOptions, serve
    if args.quantity not in quantities():
        raise OptionError(f"unknown quantity {args.quantity!r}; allowed: {', '.join(quantities())}")
    if args.mechanism:
        from ..explore._state import check_explorable
        mech = check_explorable(mechanism_from_args(args))
        options = ExplorerOptions(design=FILE_DESIGN, mechanism=mech, solution=solution_from_args(args, mech),
                                  quantity=args.quantity)
    else:
        args.design = args.design or DEFAULT_DESIGN
        mech = mechanism_from_args(args)  # checks the id and the geometry, with the usual messages
        geometry = parse_geometry(args.geometry) if args.geometry else DEFAULT_GEOMETRY
        options = ExplorerOptions(design=mech.name, geometry=tuple(geometry), solution=solution_from_args(args, mech),
                                  quantity=args.quantity, n=DEFAULT_N)
    serve(options, args.port, show=not args.no_browser)
    return 0


def register(sub):
    """Add the ``explore`` sub-command to an argparse sub-parsers object."""
    from .._constants import MAP_QUANTITIES
    p = sub.add_parser("explore", help="interactive explorer in the browser (a local web app; the explore extra)",
                       description="Start a local web app on 127.0.0.1: pick a design and solution, set r, l, e, "
                       "see the workspace map recomputed live, click or drag the end-effector to see the mechanism, "
                       "its stiffness ellipses, torques and deflections, move the preload, set a load, download "
                       "the figure, the numbers and the mechanism.  Prints the URL; Ctrl-C stops it.")
    add_design_args(p)
    add_solution_arg(p)
    p.add_argument("--quantity", default="sv", metavar="Q",
                   help=f"map quantity to start with (default sv; one of {', '.join(MAP_QUANTITIES)}, and any the "
                   "library adds)")
    p.add_argument("--port", type=int, default=5006, help="TCP port on 127.0.0.1 (default 5006; 0: any free port)")
    p.add_argument("--no-browser", action="store_true", help="do not open the page in a web browser")
    p.set_defaults(func=_cmd_explore)
