"""The ``vsmlab`` command line: argument parsing and output formats, no maths.

Every error is one line on stderr, ``vsmlab: error: ...``, with exit status 2 for bad input and 1 for a
computation that failed; ``--debug`` shows the traceback instead.  Output files are written atomically
(a temporary file in the same folder, then a rename), so a failed run leaves no half-written file.
"""

from __future__ import annotations

import argparse
import io
import json
import math
import os
import sys

import numpy as np

from .. import __version__
from ..model import DESIGN_IDS, DESIGNS, design
from ..errors import OptionError, VsmlabError
from ..io import atomic_write
from ..model import parse_solution, solutions
from ..analysis import PRELOAD_SPACES

__all__ = ["main", "build_parser", "DEFAULT_GEOMETRY"]

#: The paper's geometry A, the default of every --geometry option.
DEFAULT_GEOMETRY = "0.5,0.25,0.5"


# --------------------------------------------------------------------------------------------------
# helpers shared by the sub-commands
# --------------------------------------------------------------------------------------------------
class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line on stderr and exit status 2.

    Values that start with a minus and a digit (``--at -0.4,0.1``, ``--geometry -1,1,1``) are values, not
    options: argparse's own test accepts only single negative numbers, not comma-separated lists.
    """

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        import re
        self._negative_number_matcher = re.compile(r"^-\.?\d")

    def error(self, message):
        if "expected one argument" in message:  # a value that argparse still took for an option
            message += " (attach a value that starts with '-' with '=', e.g. --at=-0.5,0.1)"
        self.exit(2, f"vsmlab: error: {message} (see '{self.prog} --help')\n")


def _floats(text: str, n: int, what: str) -> tuple:
    parts = [p for p in str(text).replace(";", ",").split(",") if p.strip() != ""]
    try:
        vals = tuple(float(p) for p in parts)
    except ValueError:
        raise OptionError(f"{what} {text!r} must be {n} comma-separated numbers") from None
    if len(vals) != n:
        raise OptionError(f"{what} {text!r} must be {n} comma-separated numbers, got {len(vals)}")
    if not all(math.isfinite(v) for v in vals):
        raise OptionError(f"{what} {text!r} must be finite numbers")
    return vals


def parse_geometry(text) -> tuple:
    """``"R,L,E"`` -> ``(r, l, e)``; each must be a positive finite number."""
    r, l, e = _floats(text, 3, "--geometry")
    for name, v in (("r", r), ("l", l), ("e", e)):
        if v <= 0:
            raise OptionError(f"--geometry {text!r}: {name}={v:g} must be positive")
    return r, l, e


def parse_pair(text, what: str) -> tuple:
    """``"X,Y"`` -> ``(x, y)``."""
    return _floats(text, 2, what)


def _emit(text: str, output: str | None):
    """Write text to ``output`` atomically, or to stdout."""
    if output:
        with atomic_write(output) as fh:
            fh.write(text)
        print(f"wrote {output}", file=sys.stderr)
    else:
        sys.stdout.write(text)


def _add_mechanism_args(p, with_design=True):
    if with_design:
        p.add_argument("design", nargs="?", help=f"design id, one of: {', '.join(DESIGN_IDS)}")
    p.add_argument("--mechanism", metavar="FILE.toml", help="a user-defined mechanism file instead of a design id")
    p.add_argument("--geometry", metavar="R,L,E", default=None,
                   help=f"link lengths r, l and base radius e of a paper design (default {DEFAULT_GEOMETRY}); "
                   "a mechanism file sets its own")


def _mechanism_from_args(args):
    """The mechanism named by ``design`` or ``--mechanism``."""
    if getattr(args, "mechanism", None):
        if getattr(args, "design", None):
            raise OptionError("give either a design id or --mechanism FILE, not both")
        if getattr(args, "geometry", None) is not None:
            raise OptionError("--geometry sets the lengths of a paper design; a --mechanism file has its own "
                              "(edit the file, or scale it with vsmlab sweep --mechanism)")
        from ..io import load_mechanism  # user-defined mechanism files
        return load_mechanism(args.mechanism)
    if not getattr(args, "design", None):
        raise OptionError(f"a design id is needed, one of: {', '.join(DESIGN_IDS)} (or --mechanism FILE)")
    r, l, e = parse_geometry(args.geometry or DEFAULT_GEOMETRY)
    return design(args.design, r=r, l=l, e=e)


def _solution_from_args(args, mech):
    if args.solution is None:
        return tuple([1] * mech.n_legs)
    return parse_solution(args.solution, mech.n_legs)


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
        _emit(json.dumps(data, indent=1) + "\n", None)
    else:
        _emit("\n".join(lines) + "\n", None)
    return 0


# --------------------------------------------------------------------------------------------------
# table
# --------------------------------------------------------------------------------------------------
def _column_labels(n_max: int):
    return ["".join(str(s) for s in sol) for sol in solutions(n_max)]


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
            buf.write(f"{row.design},{'-'.join(map(str, row.solution))},{w},{row.points},{row.area:.8f}\n")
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
                            mechanisms=mechanisms, progress=True)
    empty = {}
    for row in table.rows:
        if row.wssm is None:
            empty.setdefault(row.design, []).append("".join(map(str, row.solution)))
    if empty:  # one line however many cells are empty
        n_sol = {d: sum(r.design == d for r in table.rows) for d in empty}
        parts = [f"{d} (all {n_sol[d]} solutions)" if len(s) == n_sol[d] else f"{d} (solutions {', '.join(s)})"
                 for d, s in empty.items()]
        n_empty = sum(len(s) for s in empty.values())
        print(f"vsmlab: warning: empty workspace (wssm null, 0 points) in {n_empty} of {len(table.rows)} "
              f"cells: {'; '.join(parts)}", file=sys.stderr)
    _emit(format_table(table, args.format, show_geometry=bool(designs)), args.output)
    return 0


# --------------------------------------------------------------------------------------------------
# point
# --------------------------------------------------------------------------------------------------
def _cmd_point(args):
    from ..analysis import configure
    from ..analysis import stiffness_range
    mech = _mechanism_from_args(args)
    sol = _solution_from_args(args, mech)
    x = parse_pair(args.at, "--at")
    load = parse_pair(args.load, "--load") if args.load else None
    cfg = configure(mech, [x], sol, strict=True)
    res = stiffness_range(cfg, load=load, space=args.preload_space, geometric=args.geometric_stiffness,
                          progress=True)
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
        _emit(json.dumps(data, indent=1, allow_nan=False) + "\n", None)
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
    _emit("\n".join(out) + "\n", None)
    return 0


# --------------------------------------------------------------------------------------------------
# parser and entry point
# --------------------------------------------------------------------------------------------------
def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="vsmlab", description="Stiffness analysis and design of planar variable stiffness "
                     "mechanisms (Stoeffler, Kumar, Mueller: A Comparative Study on 2-DOF VSMs).")
    parser.add_argument("--version", action="version", version=f"vsmlab {__version__}")
    parser.add_argument("--debug", action="store_true", help="show the traceback of an error")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    p = sub.add_parser("designs", help="list the six paper designs with their legs and joint types")
    p.add_argument("--format", choices=("text", "json"), default="text")
    p.set_defaults(func=_cmd_designs)

    p = sub.add_parser("table", help="wssm of every design and kinematic solution (the paper's Table 1)")
    p.add_argument("--geometry", metavar="R,L,E", default="0.5,0.25,0.5",
                   help="link lengths and base radius (default: the paper's geometry A, 0.5,0.25,0.5)")
    p.add_argument("--design", action="append", metavar="ID",
                   help=f"design id (repeatable; default all six): {', '.join(DESIGN_IDS)}")
    p.add_argument("--mechanism", action="append", metavar="FILE.toml",
                   help="a mechanism file (repeatable), a row named by the file's name; --geometry does not "
                   "apply to it; without --design only the files are tabulated")
    p.add_argument("--resolution", type=int, default=201, metavar="N", help="grid points per axis (default 201)")
    p.add_argument("--preload-space", choices=PRELOAD_SPACES, default="consistent",
                   help="ker(A^T) (consistent, default) or the paper's ker(J)")
    p.add_argument("--format", choices=("text", "markdown", "csv", "json"), default="text")
    p.add_argument("--output", metavar="PATH", help="write to a file instead of stdout")
    p.set_defaults(func=_cmd_table)

    p = sub.add_parser("point", help="stiffness range at one pose: min and max ln det K_x, torques, deflections")
    _add_mechanism_args(p)
    p.add_argument("--solution", metavar="S1,S2,...", help="kinematic solution, leg 1 first (default all 1)")
    p.add_argument("--at", metavar="X,Y", required=True, help="end-effector position")
    p.add_argument("--load", metavar="FX,FY", help="external force on the end-effector (default none)")
    p.add_argument("--preload-space", choices=PRELOAD_SPACES, default="consistent")
    p.add_argument("--geometric-stiffness", action="store_true",
                   help="include the load-dependent term sum_j tau_j H_j (off, as in the paper)")
    p.add_argument("--format", choices=("text", "json"), default="text")
    p.set_defaults(func=_cmd_point)

    _register_extensions(sub)
    return parser


def _register_extensions(sub):
    """Sub-commands that live in their own modules: pictures (map, draw), the report, sweeps."""
    from . import _pictures as cli_pictures
    from . import _reproduce as cli_report
    from . import _sweep as cli_sweep
    for module in (cli_pictures, cli_report, cli_sweep):
        module.register(sub)


def main(argv=None) -> int:
    """Run the command line; returns the exit status."""
    parser = build_parser()
    argv = list(sys.argv[1:] if argv is None else argv)
    # --debug is accepted anywhere on the line, also after the sub-command
    debug = "--debug" in argv
    args = parser.parse_args([a for a in argv if a != "--debug"])
    args.debug = debug
    if not getattr(args, "func", None):
        parser.print_help()
        return 0
    try:
        return int(args.func(args) or 0)
    except VsmlabError as exc:
        if args.debug:
            raise
        print(f"vsmlab: error: {exc}", file=sys.stderr)
        return exc.exit_status
    except KeyboardInterrupt:
        print("vsmlab: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0
    except Exception as exc:  # a bug: still one line, with a hint
        if args.debug:
            raise
        msg = str(exc).splitlines()[0] if str(exc) else ""
        print(f"vsmlab: internal error: {type(exc).__name__}: {msg} (run with --debug for the traceback)",
              file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
