"""The ``vsmlab sweep`` sub-command: design sweeps over (r, l, e) on Dask (see :mod:`vsmlab.sweeps`)."""

from __future__ import annotations

import math
import os
import sys

from .._constants import DEFAULT_GEOMETRY, DESIGN_IDS
from .._shared import solution_text
from ..errors import OptionError
from ._options import (add_cluster_args, add_computation_args, add_platform_args, check_folder, load_from_args, parse_degrees,
                       platform_from_args, require_extra, scheduler_from_args, warn_if_slow)
from ._progress import TqdmProgress

__all__ = ["register", "parse_range"]


def parse_range(text, what: str) -> tuple:
    """``"A:B:N"`` (N equally spaced values from A to B), ``"V"`` or ``"V1,V2,..."`` -> tuple of float.

    Raises
    ------
    OptionError
        Unless every value is a positive finite number and N a positive integer.
    """
    s = str(text).strip()
    try:
        if ":" in s:
            parts = s.split(":")
            if len(parts) != 3:
                raise ValueError
            a, b = float(parts[0]), float(parts[1])
            n = int(parts[2])
            if n < 1 or (n == 1 and a != b):
                raise OptionError(f"{what} {text!r}: N={n} must be a positive integer (N = 1 needs A = B)")
            import numpy as np
            values = tuple(float(v) for v in np.linspace(a, b, n))
        else:
            values = tuple(float(v) for v in s.split(",") if v.strip())
    except ValueError:
        raise OptionError(f"{what} {text!r} must be A:B:N (N values from A to B), a number, or comma-separated "
                          "numbers") from None
    if not values:
        raise OptionError(f"{what} {text!r} has no values")
    for v in values:
        if not (math.isfinite(v) and v > 0):
            raise OptionError(f"{what} {text!r}: every value must be a positive finite number, got {v:g}")
    return values


def _parse_solutions(text):
    s = str(text).strip()
    if s == "all":
        return "all"
    sols = [p for p in s.split(";") if p.strip()]
    if not sols:
        raise OptionError(f"--solutions {text!r} must be 'all' or solutions separated by ';', such as "
                          "'1-1-1;2-1-1' (each as --solution takes it: 1-1-1, 1,1,1, 111 or [1,1,1])")
    return sols


def _warn_if_slow(target, r, l, e, resolution, load, geometric, platform, solutions, workers) -> None:
    """The estimate of a sweep (:func:`warn_if_slow`): every geometry as the one in the middle of the ranges."""
    mid = [values[len(values) // 2] for values in (r, l, e)]
    if isinstance(target, list):
        from ..model import design
        mechs = [design(d, r=mid[0], l=mid[1], e=mid[2], platform=platform) for d in target]
    else:  # the scale factors of a mechanism file: its own lengths times the middle ones
        from ..sweeps import scaled_mechanism
        mechs = [scaled_mechanism(target, *mid)]
    n_solutions = [2 ** m.n_legs if _parse_solutions(solutions) == "all" else len(_parse_solutions(solutions))
                   for m in mechs]
    warn_if_slow(list(zip(mechs, n_solutions)), resolution, load, geometric, "this sweep",
                 cores=workers, times=len(r) * len(l) * len(e))


def _cmd_sweep(args):
    from ..io import load_mechanism
    from ..sweeps import TIE, sweep
    from ..viz import figure_format, plot_sweep, save_figure
    from ..analysis import check_resolution

    if args.mechanism and args.designs:
        raise OptionError("give design ids or --mechanism FILE, not both")
    if args.mechanism:
        target = load_mechanism(args.mechanism)
        e_default = "1"
    else:
        if not args.designs:
            raise OptionError(f"a design id is needed (or 'all', or --mechanism FILE): {', '.join(DESIGN_IDS)}")
        ids = list(DESIGN_IDS) if args.designs == ["all"] else args.designs
        from ..model import design_info
        target = [design_info(d).id for d in ids]  # unknown ids fail before any work
        e_default = f"{DEFAULT_GEOMETRY[2]:g}"
    r = parse_range(args.r, "--r")
    l = parse_range(args.l, "--l")
    e = parse_range(args.e if args.e is not None else e_default, "--e")
    resolution = check_resolution(args.resolution)
    plot = None if args.no_plot else (args.plot or os.path.splitext(args.output)[0] + ".png")
    check_folder(args.output, "--output")  # before any work: the folder exists and is writable
    if plot is not None:
        figure_format(plot)  # the one check of figure extensions: .png, .svg or .pdf
        check_folder(plot, "--plot")
    scheduler = scheduler_from_args(args)
    platform = platform_from_args(args)
    if platform and args.mechanism:
        raise OptionError("--platform puts the paper designs on a platform; a --mechanism file sets its own "
                          "(platform = {radius = A} in the file)")
    if args.characteristic_length is not None:
        raise OptionError("sweep takes the characteristic length of the platform from the mechanism (its radius, "
                          "or characteristic_length in a --mechanism file); --characteristic-length does not apply")
    orientation = 0.0 if args.orientation is None else math.radians(parse_degrees(args.orientation, "--orientation"))
    load = load_from_args(args, 3 if (platform or args.mechanism) else 2)
    if scheduler is None and args.workers is None:
        scheduler = "auto"  # serial where a local cluster cannot pay off (the library's estimate says)
    if scheduler not in ("serial", "auto"):  # before any work: a core-only install has no Dask
        require_extra("distributed", command="sweep", what="Dask", extra="sweep")
    _warn_if_slow(target, r, l, e, resolution, load, args.geometric_stiffness, platform, args.solutions,
                  1 if scheduler == "serial" else args.workers)
    try:
        result = sweep(target, r=r, l=l, e=e, solutions=_parse_solutions(args.solutions), resolution=resolution,
                       space=args.preload_space, output=args.output, scheduler=scheduler, n_workers=args.workers,
                       progress=TqdmProgress(), load=load, geometric=args.geometric_stiffness, platform=platform,
                       orientation=orientation)
    except KeyboardInterrupt:
        print(f"vsmlab: sweep interrupted; finished rows are in {args.output}, run the same command again to "
              "resume", file=sys.stderr)
        return 130
    if result.scheduler_reason:
        print(f"vsmlab: note: {result.scheduler_reason}", file=sys.stderr)
    print(f"wrote {args.output}", file=sys.stderr)
    if plot is not None:
        save_figure(plot_sweep(result), plot)
        print(f"wrote {plot}", file=sys.stderr)
    n_geo = len(r) * len(l) * len(e)
    lines = [f"sweep: {len(result.designs())} design(s) x {n_geo} geometries, {len(result.rows)} rows "
             f"({result.computed} computed, {result.skipped} resumed from {args.output}) in {result.seconds:.1f} s "
             f"on {result.scheduler}; N = {result.resolution}, preload space {result.space}"
             + (f", load ({', '.join(f'{v:g}' for v in load)})" if load is not None and any(load) else "")
             + (", geometric stiffness term" if args.geometric_stiffness else "")]
    if args.mechanism:
        lines.append("r, l, e are scale factors of the mechanism file's link lengths and base offsets")
    lines.append("best geometry per design (largest wssm over geometries and solutions):")
    width = max([len(d) for d in result.designs()] + [6])
    best = result.best()
    sw = max([len(solution_text(b.solution)) + 1 for b in best.values() if b is not None] + [9])
    lines.append(f"{'design':<{width}} {'r':>7} {'l':>7} {'e':>7} {'solution':>{sw}} {'wssm':>7} {'points':>7} "
                 f"{'area':>8}")
    for d in result.designs():
        b = best.get(d)
        if b is None:
            lines.append(f"{d:<{width}}   (every workspace empty)")
            continue
        ws = [row.wssm for row in result.rows if row.design == d and row.wssm is not None]
        tie = "  (same wssm for every geometry and solution: the largest area is shown)" if (
            len(ws) > 1 and max(ws) - min(ws) <= TIE) else ""
        lines.append(f"{d:<{width}} {b.r:>7.4g} {b.l:>7.4g} {b.e:>7.4g} {solution_text(b.solution):>{sw}} "
                     f"{b.wssm:>7.4f} {b.points:>7d} {b.area:>8.4f}{tie}")
    empty = sum(row.wssm is None for row in result.rows)
    if empty:
        lines.append(f"{empty} row(s) have an empty workspace (wssm empty in the CSV)")
    sys.stdout.write("\n".join(lines) + "\n")
    return 0


def register(sub) -> None:
    """Add the ``sweep`` sub-command to an argparse sub-parsers object."""
    p = sub.add_parser(
        "sweep", help="wssm and workspace area over a grid of geometries (r, l, e), on Dask",
        description="Compute wssm and the workspace area for every geometry and kinematic solution, one CSV row "
        "each, on a Dask cluster (by default a local one with one worker process per core).  Rows are "
        "appended to --output as they finish; running the same command again resumes, skipping the rows "
        "already in the file.  A plot shows wssm of the best solution over (r, l) per design and the Pareto "
        "front of wssm against area.")
    p.add_argument("designs", nargs="*", metavar="DESIGN",
                   help=f"design ids, or 'all': {', '.join(DESIGN_IDS)}")
    p.add_argument("--mechanism", metavar="FILE.toml",
                   help="a mechanism file instead of design ids; then --r and --l are FACTORS that multiply every "
                   "leg's r and l, and --e a factor scaling the bases about their centroid (1 = as in the file)")
    p.add_argument("--r", required=True, metavar="A:B:N",
                   help="proximal link lengths: A:B:N (N values from A to B), a value, or V1,V2,...")
    p.add_argument("--l", required=True, metavar="A:B:N", help="distal link lengths, as --r")
    p.add_argument("--e", metavar="A:B:N", help="base circle radius, as --r (default 0.5; 1 for --mechanism)")
    p.add_argument("--solutions", default="all", metavar="all|S;S",
                   help="kinematic solutions: all (default) or several separated by ';', e.g. '1-1-1;2-1-1' "
                   "(leg 1 first; 1,1,1, 111 and [1,1,1] work too)")
    add_computation_args(p)
    add_platform_args(p)
    p.add_argument("--output", default="sweep.csv", metavar="PATH",
                   help="CSV the rows are appended to; an existing one is resumed (default sweep.csv)")
    p.add_argument("--plot", metavar="PATH", help="plot file, .png/.pdf/.svg (default: --output with .png)")
    p.add_argument("--no-plot", action="store_true", help="do not write the plot")
    add_cluster_args(p, metavar="ADDRESS", scheduler_help="address of a running Dask scheduler (tcp://host:port), or "
                     "'serial' for no Dask; default a new local cluster for the rows that would take longer in this "
                     "process than starting one costs (a note says so); --workers N always starts one")
    p.set_defaults(func=_cmd_sweep)
