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
    n = check_resolution(args.resolution)
    prepare_output_dir(args.output)  # a bad folder fails before any work, with one error line
    print(f"vsmlab reproduce: computing Table 1 (2 geometries x 2 preload spaces, N = {n}) and the figures "
          f"into {args.output}/ ...", file=sys.stderr)
    res = write_report(args.output, resolution=n, progress=TqdmProgress())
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
                                   "the paper's design conclusions, draw Figure 4, the design overview, the base "
                                   "geometry and sv maps, and write report.md, report.html (images embedded) and "
                                   "the PNG figures into the output folder.")
    p.add_argument("--output", metavar="DIR", default="out", help="output folder (default out/, created if missing)")
    add_resolution_arg(p, what="grid points per axis of every workspace")
    p.set_defaults(func=_cmd_reproduce)
