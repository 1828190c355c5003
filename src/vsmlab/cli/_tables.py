"""The ``designs``, ``table`` and ``point`` sub-commands: the paper's designs, Table 1, one pose."""

from __future__ import annotations

import io
import json
import math
import sys

import numpy as np

from .._shared import solution_text
from ..errors import OptionError
from ..model import DESIGN_IDS, DESIGNS, design, solutions
from ._options import (DEFAULT_GEOMETRY_TEXT, add_design_args, add_preload_space_arg, add_resolution_arg,
                       add_solution_arg, emit, mechanism_from_args, parse_geometry, parse_pair, solution_from_args)
from ._progress import TqdmProgress

__all__ = ["register", "format_table"]


# --------------------------------------------------------------------------------------------------
# designs
# --------------------------------------------------------------------------------------------------
def _cmd_designs(args):
    lines = [f"{'id':<12} {'legs':>4} {'p':>2} {'motors':>6}  joints (base/elbow per leg)   group"]
    for d in DESIGNS.values():
        joints = "  ".join(f"{b}/{e}" for b, e in d.legs)
        lines.append(f"{d.id:<12} {d.n_legs:>4} {d.p:>2} {d.n_motors:>6}  {joints:<29} {d.group}")
    if args.format == "json":
        data = [{"id": d.id, "legs": [{"base": b, "elbow": e} for b, e in d.legs], "p": d.p,
                 "motors": d.n_motors, "solutions": 2 ** d.n_legs, "group": d.group} for d in DESIGNS.values()]
        emit(json.dumps(data, indent=1) + "\n", None)
    else:
        emit("\n".join(lines) + "\n", None)
    return 0


# --------------------------------------------------------------------------------------------------
# table
# --------------------------------------------------------------------------------------------------
def _column_labels(n_max: int):
    return [solution_text(sol) for sol in solutions(n_max)]


def format_table(table, fmt: str, *, show_geometry: bool = True) -> str:
    """Lay a :class:`~vsmlab.metrics.StiffnessTable` out as text, Markdown, CSV or JSON.

    ``show_geometry=False`` leaves the paper-design geometry out of the title (a table of mechanism files
    only, whose lengths are their own)."""
    if fmt == "json":
        return json.dumps(table.as_dict(), indent=1) + "\n"
    if fmt == "csv":
        buf = io.StringIO()
        buf.write("design,solution,wssm,points,area\n")
        for row in table.rows:
            w = "" if row.wssm is None else f"{row.wssm:.6f}"
            buf.write(f"{row.design},{solution_text(row.solution, 'dashed')},{w},{row.points},{row.area:.8f}\n")
        return buf.getvalue()
    designs = table.designs()
    n_max = max(len(r.solution) for r in table.rows)
    cols = _column_labels(n_max)
    grid = {d: [] for d in designs}
    for row in table.rows:
        grid[row.design].append("empty" if row.wssm is None else f"{row.wssm:.3f}")
    r, l, e = table.geometry
    where = f"r={r:g} l={l:g} e={e:g}, " if show_geometry else "mechanism files, "
    title = (f"wssm by design and kinematic solution: {where}N={table.resolution}, "
             f"preload space {table.preload_space}")
    if fmt == "markdown":
        out = [f"**{title}** (solutions leg 1 first)", "",
               "| design | " + " | ".join(cols) + " |", "|---|" + "---|" * len(cols)]
        for d in designs:
            cells = grid[d] + ["-"] * (len(cols) - len(grid[d]))
            out.append(f"| {d} | " + " | ".join(cells) + " |")
        return "\n".join(out) + "\n"
    width = max(12, max(len(d) for d in designs) + 1)
    out = [title, "solutions: leg 1 first, leg 1 varying fastest", "",
           f"{'design':<{width}}" + "".join(f"{c:>7}" for c in cols)]
    for d in designs:
        cells = grid[d] + ["-"] * (len(cols) - len(grid[d]))
        out.append(f"{d:<{width}}" + "".join(f"{c:>7}" for c in cells))
    return "\n".join(out) + "\n"


def _cmd_table(args):
    from ..analysis import stiffness_table
    from ..analysis import check_resolution
    r, l, e = parse_geometry(args.geometry)
    designs = args.design or ([] if args.mechanism else list(DESIGN_IDS))
    for d in designs:
        design(d)  # unknown ids fail before any work
    check_resolution(args.resolution)
    mechanisms = None
    if args.mechanism:  # user-defined mechanism files, after the designs
        from ..io import load_mechanism
        mechanisms = {d: design(d, r=r, l=l, e=e) for d in designs}
        for path in args.mechanism:
            m = load_mechanism(path)
            if m.name in mechanisms:
                raise OptionError(f"--mechanism {path}: a row named {m.name!r} is already in the table; "
                                  "give the file another name = \"...\"")
            mechanisms[m.name] = m
    table = stiffness_table(designs, r=r, l=l, e=e, resolution=args.resolution, space=args.preload_space,
                            mechanisms=mechanisms, progress=TqdmProgress())
    empty = {}
    for row in table.rows:
        if row.wssm is None:
            empty.setdefault(row.design, []).append(solution_text(row.solution))
    if empty:  # one line however many cells are empty
        n_sol = {d: sum(r.design == d for r in table.rows) for d in empty}
        parts = [f"{d} (all {n_sol[d]} solutions)" if len(s) == n_sol[d] else f"{d} (solutions {', '.join(s)})"
                 for d, s in empty.items()]
        n_empty = sum(len(s) for s in empty.values())
        print(f"vsmlab: warning: empty workspace (wssm null, 0 points) in {n_empty} of {len(table.rows)} "
              f"cells: {'; '.join(parts)}", file=sys.stderr)
    emit(format_table(table, args.format, show_geometry=bool(designs)), args.output)
    return 0


# --------------------------------------------------------------------------------------------------
# point
# --------------------------------------------------------------------------------------------------
def _cmd_point(args):
    from ..analysis import configure
    from ..analysis import stiffness_range
    mech = mechanism_from_args(args)
    sol = solution_from_args(args, mech)
    x = parse_pair(args.at, "--at")
    load = parse_pair(args.load, "--load") if args.load else None
    cfg = configure(mech, [x], sol, strict=True)
    res = stiffness_range(cfg, load=load, space=args.preload_space, geometric=args.geometric_stiffness,
                          progress=TqdmProgress())
    if not res.feasible[0]:
        from ..errors import LoadCapacityError
        caps = ", ".join(f"{c.label} {c.joint.torque_capacity():.6g}" for c in mech.actuated)
        raise LoadCapacityError(
            f"load {list(load)} at pose {list(x)} is beyond what the springs can balance within "
            f"|gamma| <= gamma_max: no preload keeps every joint torque within its capacity ({caps}); "
            "reduce the load or choose another pose")
    labels = mech.spring_labels
    coords = [c.label for c in mech.actuated]
    data = {"design": mech.name, "solution": list(sol), "x": list(x),
            "load": [float(v) for v in res.load], "preload_space": res.preload_space,
            "geometric_stiffness": res.geometric, "method": res.method,
            "condition_index": float(cfg.condition[0]), "actuated": coords, "springs": list(labels)}
    for name, ext in (("min", res.minimum), ("max", res.maximum)):
        data[name] = {"lndet": float(ext.lndet[0]), "K": ext.K[0].tolist(), "torque": ext.torque[0].tolist(),
                      "deflection": ext.deflection[0].tolist(),
                      "residual_force": ext.residual_force[0].tolist()}
    data["sv"] = float(res.sv[0])
    # ln det K_x is -inf where K_x is not positive definite (possible with the geometric term): said plainly,
    # and null in JSON (which has no infinities), never a silent NaN.
    not_pd = [name for name in ("min", "max") if not math.isfinite(data[name]["lndet"])]
    if not_pd:
        print(f"vsmlab: warning: K_x at the {' and '.join(not_pd)} is not positive definite (ln det K_x = "
              f"{data[not_pd[0]]['lndet']}), so sv is undefined (null); this happens with "
              "--geometric-stiffness when a preload makes the pose unstable", file=sys.stderr)
        for name in not_pd:
            data[name]["lndet"] = None
        data["sv"] = None
    if args.format == "json":
        emit(json.dumps(data, indent=1, allow_nan=False) + "\n", None)
        return 0
    out = [f"{mech.name}  solution {list(sol)}  at ({x[0]:g}, {x[1]:g})  load ({res.load[0]:g}, {res.load[1]:g})",
           f"preload space {res.preload_space}, geometric term {'on' if res.geometric else 'off'}, "
           f"method {res.method}",
           f"condition index {data['condition_index']:.6g}"]
    for name in ("min", "max"):
        d = data[name]
        K = np.asarray(d["K"])
        out.append(f"{name}: ln det K_x = " + ("undefined (K_x not positive definite)" if d["lndet"] is None
                                                else f"{d['lndet']:.6f}"))
        out.append(f"  K_x = [[{K[0, 0]:.6g}, {K[0, 1]:.6g}], [{K[1, 0]:.6g}, {K[1, 1]:.6g}]]")
        out.append("  torques:     " + ", ".join(f"{c}={t:.6g}" for c, t in zip(coords, d["torque"])))
        out.append("  deflections: " + ", ".join(f"{c}={g:.6g}" for c, g in zip(labels, d["deflection"])))
        if res.preload_space == "paper":
            rf = d["residual_force"]
            out.append(f"  residual end-effector force of the preload: ({rf[0]:.6g}, {rf[1]:.6g})")
    out.append("sv = undefined" if data["sv"] is None else f"sv = {data['sv']:.6f}")
    emit("\n".join(out) + "\n", None)
    return 0


# --------------------------------------------------------------------------------------------------
# registration
# --------------------------------------------------------------------------------------------------
def register(sub) -> None:
    """Add the ``designs``, ``table`` and ``point`` sub-commands to an argparse sub-parsers object."""
    p = sub.add_parser("designs", help="list the six paper designs with their legs and joint types")
    p.add_argument("--format", choices=("text", "json"), default="text")
    p.set_defaults(func=_cmd_designs)

    p = sub.add_parser("table", help="wssm of every design and kinematic solution (the paper's Table 1)")
    p.add_argument("--geometry", metavar="R,L,E", default=DEFAULT_GEOMETRY_TEXT,
                   help=f"link lengths and base radius (default: the paper's geometry A, {DEFAULT_GEOMETRY_TEXT})")
    p.add_argument("--design", action="append", metavar="ID",
                   help=f"design id (repeatable; default all six): {', '.join(DESIGN_IDS)}")
    p.add_argument("--mechanism", action="append", metavar="FILE.toml",
                   help="a mechanism file (repeatable), a row named by the file's name; --geometry does not "
                   "apply to it; without --design only the files are tabulated")
    add_resolution_arg(p)
    add_preload_space_arg(p)
    p.add_argument("--format", choices=("text", "markdown", "csv", "json"), default="text")
    p.add_argument("--output", metavar="PATH", help="write to a file instead of stdout")
    p.set_defaults(func=_cmd_table)

    p = sub.add_parser("point", help="stiffness range at one pose: min and max ln det K_x, torques, deflections")
    add_design_args(p)
    add_solution_arg(p)
    p.add_argument("--at", metavar="X,Y", required=True, help="end-effector position")
    p.add_argument("--load", metavar="FX,FY", help="external force on the end-effector (default none)")
    add_preload_space_arg(p)
    p.add_argument("--geometric-stiffness", action="store_true",
                   help="include the load-dependent term sum_j tau_j H_j (off, as in the paper)")
    p.add_argument("--format", choices=("text", "json"), default="text")
    p.set_defaults(func=_cmd_point)
