"""``vsmlab reproduce``: the reproduction report (see :mod:`vsmlab.report`).

Registered by :func:`vsmlab.cli.build_parser` through :func:`register`.
"""

from __future__ import annotations

import sys

from ._options import add_resolution_arg
from ._progress import TqdmProgress

__all__ = ["register"]


def _cmd_reproduce(args):
    from ..analysis import check_resolution
    from ..report import prepare_output_dir, write_report
    from ..report import tables_under_load_resolution
    n = check_resolution(args.resolution)
    n_loaded = tables_under_load_resolution(n, args.loaded_resolution)
    prepare_output_dir(args.output)  # a bad folder fails before any work, with one error line
    print(f"vsmlab reproduce: computing Table 1 (2 geometries x 2 preload spaces, N = {n}), Table 1 under two "
          f"loads (N = {n_loaded}), the 3-DOF section (2R^R^R and 4R^RR on a platform at phi = 0 and 30 deg, N = {n}) "
          f"and the figures into {args.output}/ ...", file=sys.stderr)
    # each file is written atomically; not as one group: the report reads its own figures back to embed them
    res = write_report(args.output, resolution=n, progress=TqdmProgress(), loaded_resolution=n_loaded)
    for name, seconds in res.timings:
        print(f"  {seconds:7.2f} s  {name}", file=sys.stderr)
    print(f"  {res.total_seconds:7.2f} s  total", file=sys.stderr)
    print(f"report: {res.html}")
    print(f"report: {res.markdown}")
    print("figures: " + ", ".join(str(p) for p in res.figures))
    return 0


def register(sub):
    """Add the ``reproduce`` sub-command to the ``vsmlab`` sub-parsers ``sub``."""
    p = sub.add_parser("reproduce", help="recompute the paper's Table 1 and figures; write report.md and a "
                                         "self-contained report.html",
                       description="Compute Table 1 for both paper geometries under both preload spaces, check "
                                   "the paper's design conclusions, compute Table 1 under loads and the 3-DOF "
                                   "section (wssm of 2R^R^R and 4R^RR on a platform of radius 0.1 at phi = 0 and "
                                   "30 degrees, with an orientation map), draw Figure 4, the design overview, the "
                                   "base geometry and sv maps, and write report.md, report.html (images embedded) "
                                   "and the PNG figures into the output folder.")
    p.add_argument("--output", metavar="DIR", default="out", help="output folder (default out/, created if missing)")
    add_resolution_arg(p, what="grid points per axis of every workspace of the paper's Table 1")
    p.add_argument("--loaded-resolution", metavar="N", type=int, default=None,
                   help="grid points per axis of the tables under a load (default 201, or --resolution if "
                        "smaller)")
    p.set_defaults(func=_cmd_reproduce)
