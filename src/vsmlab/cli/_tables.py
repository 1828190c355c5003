"""The ``designs``, ``table`` and ``point`` sub-commands: the paper's designs, Table 1, one pose.

Nothing numerical is imported at module level: ``vsmlab --help`` builds these parsers without NumPy.
"""

from __future__ import annotations

import io
import json
import math
import sys

from .._constants import DESIGN_IDS
from .._shared import solution_text
from ..errors import OptionError
from ._options import (DEFAULT_GEOMETRY_TEXT, add_computation_args, add_direction_arg, add_platform_args,
                       add_pose_args,
                       check_folder, direction_from_args, emit, load_from_args, mechanism_from_args,
                       orientation_from_args, parse_at, parse_geometry, platform_from_args, solution_from_args,
                       warn_if_not_stiffening, warn_if_slow, with_characteristic_length)
from ._progress import TqdmProgress

__all__ = ["register", "format_table", "format_designs"]


def _aligned(rows, align: str, gap: str = "  ") -> list:
    """Rows of cells as lines, each column as wide as its widest cell; ``align`` has ``<`` or ``>`` per column."""
    widths = [max(len(r[i]) for r in rows) for i in range(len(align))]
    return [gap.join(f"{c:{a}{w}}" for c, a, w in zip(r, align, widths)).rstrip() for r in rows]


# --------------------------------------------------------------------------------------------------
# designs
# --------------------------------------------------------------------------------------------------
def format_designs(designs) -> str:
    """The ``vsmlab designs`` text: one line per design, every column as wide as its content.

    Parameters
    ----------
    designs : iterable of DesignInfo

    Returns
    -------
    str
    """
    designs = list(designs)
    head = ("id", "legs", "p", "motors", "joints (base/elbow per leg)", "group")
    leg = max(len(f"{b}/{e}") for d in designs for b, e in d.legs)  # legs as sub-columns: leg 2 under leg 2
    rows = [(d.id, str(d.n_legs), str(d.p), str(d.n_motors),
             "  ".join(f"{b + '/' + e:<{leg}}" for b, e in d.legs).rstrip(), d.group) for d in designs]
    return "\n".join(_aligned([head, *rows], "<>>><<")) + "\n"


def _cmd_designs(args):
    from ..model import DESIGNS
    if args.format == "json":
        data = [{"id": d.id, "legs": [{"base": b, "elbow": e} for b, e in d.legs], "p": d.p,
                 "motors": d.n_motors, "solutions": 2 ** d.n_legs, "group": d.group} for d in DESIGNS.values()]
        emit(json.dumps(data, indent=1) + "\n", None)
    else:
        emit(format_designs(DESIGNS.values()), None)
    return 0


# --------------------------------------------------------------------------------------------------
# table
# --------------------------------------------------------------------------------------------------
def _column_labels(n_max: int):
    from ..model import solutions
    return [solution_text(sol) for sol in solutions(n_max)]


def format_table(table, fmt: str, *, show_geometry: bool = True) -> str:
    """Lay a :class:`~vsmlab.analysis.StiffnessTable` out as text, Markdown, CSV or JSON.

    Solutions are written ``1-2-1`` (vsmlab's one text form) in the column headers and the CSV cells; JSON
    keeps lists.  Text and Markdown columns are as wide as their widest entry, so they stay aligned.  CSV
    writes ``wssm`` to 6 decimals and ``area`` to 8 (a stated precision; JSON writes every digit), with the
    counts, the gap, the load and whether the geometric term is on in every row.  Under a load or with the
    geometric term, text and Markdown add the counts of every cell below the grid (``points = infeasible +
    unstable + unbounded + averaged``) and mark a mean over fewer points than the workspace with ``*``.
    ``show_geometry=False`` leaves the paper-design geometry out of the title (a table of mechanism files
    only, whose lengths are their own).
    """
    if fmt == "json":
        return json.dumps(table.as_dict(), indent=1, allow_nan=False) + "\n"
    loaded = any(table.load) or table.geometric
    if fmt == "csv":
        # the load and the counts in every row, so that a loaded file never looks like an unloaded one
        load_cols = ["fx", "fy", "mz"][:len(table.load)]
        buf = io.StringIO()
        buf.write(",".join(["design", "solution", "wssm", "points", "area", "infeasible", "unstable", "unbounded",
                            "averaged", "gap", "certified", *load_cols, "geometric"]) + "\n")
        for row in table.rows:
            w = "" if row.wssm is None else f"{row.wssm:.6f}"
            buf.write(",".join([row.design, solution_text(row.solution), w, str(row.points), f"{row.area:.8f}",
                                str(row.infeasible), str(row.unstable), str(row.unbounded), str(row.averaged),
                                f"{row.gap:.3g}", "true" if row.certified else "false",
                                *(f"{v:g}" for v in table.load), "true" if table.geometric else "false"]) + "\n")
        return buf.getvalue()
    designs = table.designs()
    n_max = max(len(r.solution) for r in table.rows)
    cols = _column_labels(n_max)
    grid = {d: [] for d in designs}
    for row in table.rows:
        text = "empty" if row.empty else "none" if row.wssm is None else f"{row.wssm:.3f}"
        # a mean over part of the workspace is marked: the counts below say over how many points
        grid[row.design].append(text + ("*" if loaded and not row.empty and row.averaged < row.points else ""))
    r, l, e = table.geometry
    where = f"r={r:g} l={l:g} e={e:g}, " if show_geometry else "mechanism files, "
    title = (f"wssm by design and kinematic solution: {where}N={table.resolution}, "
             f"preload space {table.preload_space}")
    if table.platform:
        title += f", platform a={table.platform:g} at phi={math.degrees(table.orientation):g} deg"
    elif table.orientation:
        title += f", platforms at phi={math.degrees(table.orientation):g} deg"
    if any(table.load):
        title += f", load ({', '.join(f'{v:g}' for v in table.load)})"
    if table.geometric:
        title += ", geometric term"
    worst = max((row.gap for row in table.rows), default=0.0)
    if loaded:
        totals = {k: sum(getattr(r, k) for r in table.rows) for k in ("points", "infeasible", "unstable",
                                                                       "unbounded", "averaged")}
        title += (f"; worst certificate gap {worst:.2g}; of {totals['points']:,} workspace points "
                  f"{totals['infeasible']:,} infeasible, {totals['unstable']:,} unstable, "
                  f"{totals['unbounded']:,} unbounded, {totals['averaged']:,} averaged")
    body = [["design", *cols]] + [[d, *grid[d], *["-"] * (len(cols) - len(grid[d]))] for d in designs]
    align = "<" + ">" * len(cols)
    legend = []
    if loaded:
        legend = ["* wssm over fewer points than the workspace: 'averaged' below; none: workspace points, but "
                  "none with a finite sv; empty: no workspace point",
                  "points = infeasible (the load cannot be held) + unstable (no preload gives a positive definite "
                  "K_x) + unbounded (sv = inf) + averaged"]
        counts = [["design", "solution", "points", "infeasible", "unstable", "unbounded", "averaged", "gap"]]
        counts += [[row.design, solution_text(row.solution), str(row.points), str(row.infeasible),
                    str(row.unstable), str(row.unbounded), str(row.averaged),
                    f"{row.gap:.2g}" + ("" if row.certified else " (not certified)")] for row in table.rows]
    if fmt == "markdown":
        def md(rows, align):
            widths = [max(3, max(len(row[i]) for row in rows)) for i in range(len(align))]
            rule = ["-" * w if a == "<" else "-" * (w - 1) + ":" for a, w in zip(align, widths)]
            return ["| " + " | ".join(f"{c:{a}{w}}" for c, a, w in zip(row, align, widths)) + " |"
                    for row in [rows[0], rule, *rows[1:]]]
        lines = [f"**{title}** (solutions leg 1 first)", "", *md(body, align)]
        if loaded:
            lines += ["", *legend, "", *md(counts, "<<>>>>>>")]
        return "\n".join(lines) + "\n"
    out = [title, "solutions: leg 1 first, leg 1 varying fastest", "", *_aligned(body, align)]
    if loaded:
        out += ["", *legend, "", *_aligned(counts, "<<>>>>>>")]
    return "\n".join(out) + "\n"


def warn_about_counts(rows, load) -> None:
    """One warning line on stderr per kind of point left out of ``wssm`` (infeasible, unstable, unbounded), one
    for cells certified only to a wider gap, and one for empty cells (no workspace point), over table rows."""
    def cells(kind):
        hit = [row for row in rows if getattr(row, kind)]
        return sum(getattr(row, kind) for row in hit), len(hit)

    total, n = cells("infeasible")
    if total:
        nowhere = sum(row.infeasible == row.points for row in rows if row.points)
        print(f"vsmlab: warning: the load ({', '.join(f'{v:g}' for v in load)}) cannot be held at {total:,} workspace "
              f"points of {n} cells (left out of wssm and counted as 'infeasible')"
              + (f"; {nowhere} cells hold it nowhere (wssm null)" if nowhere else ""), file=sys.stderr)
    total, n = cells("unstable")
    if total:
        print(f"vsmlab: warning: at {total:,} workspace points of {n} cells no preload gives a positive definite "
              "K_x: the geometric term of the load destabilises every preload (left out of wssm and counted as "
              "'unstable')", file=sys.stderr)
    total, n = cells("unbounded")
    if total:
        print(f"vsmlab: warning: at {total:,} workspace points of {n} cells some preloads make K_x lose positive "
              "definiteness, so the minimum ln det K_x is -inf and sv = inf there (left out of wssm and counted as "
              "'unbounded')", file=sys.stderr)
    wide = [row for row in rows if row.gap > 1e-6 * (1 + 1e-6)]
    if wide:
        print(f"vsmlab: warning: {len(wide)} cells have points whose extremes are certified only to a gap "
              f"of up to {max(r.gap for r in wide):.3g} in ln det (the 'gap' of each row)", file=sys.stderr)
    open_ = [row for row in rows if not row.certified and row not in wide]
    if open_:
        print(f"vsmlab: warning: {len(open_)} cells have points whose search hit its budget before proving them "
              "(certified false in JSON and CSV)", file=sys.stderr)
    empty = {}
    for row in rows:
        if row.empty:
            empty.setdefault(row.design, []).append(solution_text(row.solution))
    if empty:  # one line however many cells are empty
        n_sol = {d: sum(r.design == d for r in rows) for d in empty}
        parts = [f"{d} (all {n_sol[d]} solutions)" if len(s) == n_sol[d] else f"{d} (solutions {', '.join(s)})"
                 for d, s in empty.items()]
        n_empty = sum(len(s) for s in empty.values())
        print(f"vsmlab: warning: empty workspace (wssm null, 0 points) in {n_empty} of {len(rows)} "
              f"cells: {'; '.join(parts)}", file=sys.stderr)


def _cmd_table(args):
    from ..analysis import check_resolution, stiffness_table
    from ..model import design, design_info
    r, l, e = parse_geometry(args.geometry)
    # unknown ids fail before any work; an alias (4RhRR) names its row by the id (4R^RR)
    designs = [design_info(d).id for d in args.design] if args.design else ([] if args.mechanism else
                                                                            list(DESIGN_IDS))
    check_resolution(args.resolution)
    if args.output:  # before any work: a folder that is missing or not writable fails at once
        check_folder(args.output, "--output")
    platform = platform_from_args(args)
    left_out = []
    if platform and not args.design and not args.mechanism:  # the designs that can hold a platform
        left_out = [d for d in designs if design_info(d).p < 3]
        designs = [d for d in designs if d not in left_out]

    def build(d):
        return with_characteristic_length(design(d, r=r, l=l, e=e, platform=platform), args)

    mechanisms = None
    if args.mechanism:  # user-defined mechanism files, after the designs
        from ..io import load_mechanism
        mechanisms = {d: build(d) for d in designs}
        for path in args.mechanism:
            m = load_mechanism(path)
            if m.name in mechanisms:
                raise OptionError(f"--mechanism {path}: a row named {m.name!r} is already in the table; "
                                  "give the file another name = \"...\"")
            mechanisms[m.name] = with_characteristic_length(m, args) if m.platform is not None else m
            warn_if_not_stiffening(m)
    chosen = mechanisms or {d: build(d) for d in designs}
    orientation = orientation_from_args(args, chosen.values())
    load = load_from_args(args, max(m.dof for m in chosen.values()))
    if left_out:  # after every option is checked: an error stays the one line on stderr
        print(f"vsmlab: note: {' and '.join(left_out)} have 2 actuated coordinates and cannot hold a platform "
              "(3 degrees of freedom): left out of the table", file=sys.stderr)
    warn_if_slow([(m, 2 ** m.n_legs) for m in chosen.values()], args.resolution, load, args.geometric_stiffness,
                 "this table")
    table = stiffness_table(designs, r=r, l=l, e=e, resolution=args.resolution, space=args.preload_space,
                            mechanisms=chosen, progress=TqdmProgress(), load=load,
                            geometric=args.geometric_stiffness, platform=platform, orientation=orientation)
    warn_about_counts(table.rows, load)
    emit(format_table(table, args.format, show_geometry=bool(designs)), args.output)
    return 0


# --------------------------------------------------------------------------------------------------
# point
# --------------------------------------------------------------------------------------------------
#: What ``point`` says where K_x is not positive definite: the API's ``ln det K_x = -inf`` and ``sv = inf``.
NOT_POSITIVE_DEFINITE = "K_x not positive definite"


def _matrix_text(K) -> str:
    """``[[a, b], [c, d]]`` (any square size) to 6 significant digits."""
    return "[" + ", ".join("[" + ", ".join(f"{v:.6g}" for v in row) + "]" for row in K) + "]"


def _json_safe(value):
    """``value`` with every non-finite float (NaN, inf) as None, in nested lists and dicts: JSON has neither."""
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


#: Why a pose's extremes are undefined, by its stability (``point``'s ``"stability"`` in JSON).
STABILITY_REASONS = {
    "unbounded": "some admissible preloads drive K_x to the stability boundary (det K_x -> 0): the minimum "
                 "ln det K_x is -inf and sv = inf; the min's K_x is a feasible preload's, not positive definite",
    "unstable": "no admissible preload gives a positive definite K_x (the geometric term of the load outweighs "
                "the springs at every preload): no stable equilibrium, both extremes undefined",
}


def _point_data(mech, sol, x, cfg, res) -> dict:
    """The numbers of ``vsmlab point`` as JSON-ready values.

    ``"stability"`` is ``stable``, ``unbounded`` (the minimum is ``-inf``: its ``lndet`` and ``bound`` are
    null, with ``"positive_definite": false`` and the witness preload's numbers) or ``unstable`` (no preload
    gives a positive definite ``K_x``: ``"min"`` and ``"max"`` are null), with ``"reason"`` where it is not
    ``stable``.  Every other non-finite number is null too: JSON has no infinities.
    """
    labels = mech.spring_labels
    data = {"design": mech.name, "solution": list(sol), "x": list(x[:2])}
    if mech.platform is not None:  # the orientation as given (degrees); K_x rows and columns are x, y, phi (rad)
        data["phi_deg"] = float(x[2])
        data["platform"] = {"radius": mech.platform_radius, "characteristic_length": mech.characteristic_length,
                            "points": [list(p) for p in mech.platform.attachments]}
    data.update({
            "load": [float(v) for v in res.load], "preload_space": res.preload_space,
            "geometric_stiffness": res.geometric, "method": res.method,
            "condition_index": float(cfg.condition[0]), "actuated": [c.label for c in mech.actuated],
            "springs": list(labels)})
    stability = ("unstable" if res.unstable[0] else "unbounded" if res.unbounded[0] else "stable")
    data["stability"] = stability
    if stability != "stable":
        data["reason"] = STABILITY_REASONS[stability]
    for name, ext in (("min", res.minimum), ("max", res.maximum)):
        if stability == "unstable":
            data[name] = None
            continue
        lndet = float(ext.lndet[0])
        data[name] = {"lndet": lndet, "positive_definite": math.isfinite(lndet),
                      "K": ext.K[0].tolist(), "torque": ext.torque[0].tolist(),
                      "deflection": ext.deflection[0].tolist(), "residual_force": ext.residual_force[0].tolist()}
        # the certificate: the true extreme lies between lndet and bound (gap = |bound - lndet|)
        data[name]["bound"] = float(ext.bound[0])
        data[name]["gap"] = float(ext.gap[0])
    data["sv"] = float(res.sv[0])
    data["gap"] = float(res.gap[0])
    data["certified"] = bool(res.certified[0])
    return _json_safe(data)


def _cmd_point(args):
    from ..analysis import configure, stiffness_range
    mech = mechanism_from_args(args)
    sol = solution_from_args(args, mech)
    pose, x = parse_at(args.at, mech)
    load = load_from_args(args, mech.dof)
    direction = direction_from_args(args)  # on a platform: a translation along d at a fixed orientation
    cfg = configure(mech, [pose], sol, strict=True)
    warn_if_slow([(mech, 1)], 0, load, args.geometric_stiffness, "this pose", poses=1, cores=1)
    res = stiffness_range(cfg, load=load, space=args.preload_space, geometric=args.geometric_stiffness,
                          progress=TqdmProgress())
    if not res.feasible[0]:
        from ..errors import LoadCapacityError
        caps = ", ".join(f"{c.label} {c.joint.torque_capacity():.6g}" for c in mech.actuated)
        raise LoadCapacityError(
            f"load {list(load)} at pose {list(x)} is beyond what the springs can balance within "
            f"|gamma| <= gamma_max: no preload keeps every joint torque within its capacity ({caps}); "
            "reduce the load or choose another pose")
    data = _point_data(mech, sol, x, cfg, res)
    if direction is not None:  # the range of k_d = d^T K_x d over the preload (issue 12)
        from ..analysis import directional_range
        warn_if_slow([(mech, 1)], 0, load, args.geometric_stiffness, "this pose's k_d range", quantity="kdir",
                     poses=1, cores=1)
        kd = directional_range(cfg, "kdir", direction=direction, load=load, space=args.preload_space,
                               geometric=args.geometric_stiffness, progress=TqdmProgress())
        data["kdir"] = {"direction_deg": direction, "min": float(kd.minimum.value[0]),
                        "max": float(kd.maximum.value[0]), "min_bound": float(kd.minimum.bound[0]),
                        "max_bound": float(kd.maximum.bound[0]), "certified": bool(kd.certified[0])}
    coords, labels = data["actuated"], data["springs"]
    # not stable (possible with the geometric term): said plainly in one line, null in JSON -- never a silent NaN
    sv = float(res.sv[0])
    stability = data["stability"]
    proved = "proved by the certificate" if data["certified"] else "NOT proved: the search hit its budget"
    if stability == "unbounded":
        sv_text = f"inf (undefined: {NOT_POSITIVE_DEFINITE} at the min)"
        print("vsmlab: warning: the minimum is unbounded: preloads drive K_x to the stability boundary (K_x not "
              "positive definite at the min), so ln det K_x = -inf and sv = inf (null in JSON, stability "
              f"\"unbounded\"); {proved}", file=sys.stderr)
    elif stability == "unstable":
        sv_text = "undefined (unstable: no preload gives a positive definite K_x)"
        print("vsmlab: warning: the pose is unstable: no admissible preload gives a positive definite K_x "
              "(with --geometric-stiffness the load can destabilise every preload); both extremes and sv are "
              f"undefined (null in JSON, stability \"unstable\"); {proved}", file=sys.stderr)
    else:
        sv_text = f"{sv:.6f}"
    if args.format == "json":
        emit(json.dumps(data, indent=1, allow_nan=False) + "\n", None)
        return 0
    at = f"({x[0]:g}, {x[1]:g})" if mech.platform is None else f"({x[0]:g}, {x[1]:g}, phi = {x[2]:g} deg)"
    out = [f"{mech.name}  solution {solution_text(sol)}  at {at}  load ({', '.join(f'{v:g}' for v in res.load)})",
           f"preload space {res.preload_space}, geometric term {'on' if res.geometric else 'off'}, "
           f"method {res.method}",
           f"condition index {data['condition_index']:.6g}"]
    if mech.platform is not None:
        out.insert(2, f"platform radius {mech.platform_radius:g}, characteristic length {mech.characteristic_length:g}; "
                   "K_x rows and columns x, y, phi (phi in rad)")
    if stability == "unstable":
        out.append("unstable: " + STABILITY_REASONS["unstable"] + f" ({proved})")
    for name in ("min", "max"):
        d = data[name]
        if d is None:
            out.append(f"{name}: undefined (unstable)")
            continue
        out.append(f"{name}: ln det K_x = " + (f"{d['lndet']:.6f}" if d["positive_definite"]
                                                else f"-inf ({NOT_POSITIVE_DEFINITE})"))
        out.append(f"  K_x = {_matrix_text(d['K'])}")
        out.append("  torques:     " + ", ".join(f"{c}={t:.6g}" for c, t in zip(coords, d["torque"])))
        out.append("  deflections: " + ", ".join(f"{c}={g:.6g}" for c, g in zip(labels, d["deflection"])))
        if res.preload_space == "paper":
            rf = d["residual_force"]
            out.append(f"  residual end-effector force of the preload: ({', '.join(f'{v:.6g}' for v in rf)})")
    if stability != "unstable":
        out.append(f"certificate: the true max is within {data['max']['gap']:.2g} above, the true min within "
                   f"{data['min']['gap']:.2g} below" + ("" if data["certified"] else
                                                        " (NOT certified to the tolerance: the search hit its budget)"))
    out.append(f"sv = {sv_text}")
    if "kdir" in data:
        kd = data["kdir"]
        out.append(f"k_d along {kd['direction_deg']:g} deg: min {kd['min']:.6g}, max {kd['max']:.6g} (certified "
                   f"bounds {kd['min_bound']:.6g}, {kd['max_bound']:.6g})")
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
    add_computation_args(p)
    add_platform_args(p)
    p.add_argument("--format", choices=("text", "markdown", "csv", "json"), default="text",
                   help="text (default) and markdown: wssm to 3 decimals, a column per solution (1-1-1, 2-1-1, "
                   "...), under a load the counts of every cell below; csv: one row per cell with its counts, wssm to 6 "
                   "decimals and area to 8; json: every digit")
    p.add_argument("--output", metavar="PATH", help="write to a file instead of stdout")
    p.set_defaults(func=_cmd_table)

    p = sub.add_parser("point", help="stiffness range at one pose: min and max ln det K_x, torques, deflections",
                       description="The condition index, the minimum and maximum ln det K_x over the preload "
                       "with their K_x, joint torques and spring deflections, and sv = ln det K_max - ln det "
                       "K_min, at one pose.  With --geometric-stiffness a pose can lose stability: where some preloads "
                       "reach the stability boundary (K_x not positive definite) ln det K_x = -inf and sv = inf at "
                       "the min (\"unbounded\"); "
                       "where no preload gives a positive definite K_x the pose is \"unstable\" and both "
                       "extremes are undefined.  The text says so; JSON (which has no infinities) writes null, "
                       "with \"positive_definite\": false in that extreme, and \"stability\" and \"reason\".")
    add_pose_args(p, at_help="end-effector position; for a platform X,Y,PHI, the centre and the orientation in "
                  "degrees", platform=True)
    add_direction_arg(p, "also the min and max over the preload of k_d = d^T K_x d along this direction "
                      "(JSON: \"kdir\")")
    p.add_argument("--format", choices=("text", "json"), default="text",
                   help="text (default; 6 significant digits) or json (every digit)")
    p.set_defaults(func=_cmd_point)
