"""The stiffness-control sub-commands: ``vsmlab reach`` (reachable stiffness at a pose) and ``vsmlab preload``
(the preload that gives a target stiffness, at a pose or along a path).

Options are checked before any computation; files are written atomically, so a failed run leaves none.
"""

from __future__ import annotations

import csv
import json
import math
import os
import sys

from ..errors import FileFormatError, OptionError
from ._options import (add_direction_arg, add_dpi_arg, add_pose_args, check_folder, direction_from_args, emit,
                       load_from_args, mechanism_from_args, parse_at, parse_floats, parse_pair, solution_from_args,
                       warn_if_slow)
from ._progress import TqdmProgress

__all__ = ["register", "PATH_COLUMNS"]

#: The target columns a path file may have, by kind (besides ``x`` and ``y``).
PATH_COLUMNS = {"K": ("kxx", "kxy", "kyy"), "lndet": ("lndet",), "kdir": ("direction_deg", "kdir")}


_check_folder = check_folder


def _json_float(v):
    v = float(v)
    return v if math.isfinite(v) else None


# --------------------------------------------------------------------------------------------------
# reach
# --------------------------------------------------------------------------------------------------
def _cmd_reach(args):
    from ..analysis import configure, stiffness_envelope
    from ..viz import figure_format, reach_figure, save_figure
    figure_format(args.output)
    _check_folder(args.output, "--output")
    if args.data:
        from ..io import check_extension
        check_extension(args.data, ("csv",), "reach data")
        _check_folder(args.data, "--data")
    if args.directions < 2 or args.directions > 3600:
        raise OptionError(f"--directions {args.directions} must be between 2 and 3600")
    mech = mechanism_from_args(args)
    sol = solution_from_args(args, mech)
    # a platform's pose is X,Y,PHI; its envelope is that of k_d = d^T K_X d over translations at that orientation
    pose, x = parse_at(args.at, mech)
    load = load_from_args(args, mech.dof)
    cfg = configure(mech, [pose], sol, strict=True)
    # the envelope is one certified k_d range per direction, in this process
    warn_if_slow([(mech, 1)], 0, load, args.geometric_stiffness, "this envelope", quantity="kdir",
                 poses=args.directions, cores=1)
    env = stiffness_envelope(cfg, directions=args.directions, load=load, space=args.preload_space,
                             geometric=args.geometric_stiffness, progress=TqdmProgress())
    if not math.isfinite(float(env.kdir_max[0, 0])):
        from ..errors import LoadCapacityError
        raise LoadCapacityError(f"load {list(load)} at pose {list(x)} is beyond what the springs can balance within "
                                "|gamma| <= gamma_max; reduce the load or choose another pose")
    fig = reach_figure(env, mechanism=mech, solution=sol, load=load)
    from ..io import atomic_group
    with atomic_group():  # the figure and the data: both or neither
        save_figure(fig, args.output, dpi=args.dpi)
        if args.data:
            from ..io import float_text
            lines = ["direction_deg,kdir_min,kdir_max,kdir_min_bound,kdir_max_bound,certified"]
            for k, a in enumerate(env.direction_deg):
                lines.append(",".join([float_text(a), float_text(env.kdir_min[0, k]), float_text(env.kdir_max[0, k]),
                                       float_text(env.bound_min[0, k]), float_text(env.bound_max[0, k]),
                                       str(bool(env.certified[0, k])).lower()]))
            emit("\n".join(lines) + "\n", args.data, quiet=True)
    print(f"wrote {args.output}", file=sys.stderr)
    if args.data:
        print(f"wrote {args.data}", file=sys.stderr)
    return 0


# --------------------------------------------------------------------------------------------------
# preload
# --------------------------------------------------------------------------------------------------
def _target_from_args(args):
    """The target of the options, as a dict of one kind, or None (``--path`` gives the targets)."""
    given = [name for name, v in (("--target-k", args.target_k), ("--target-lndet", args.target_lndet),
                                  ("--target-kdir", args.target_kdir)) if v is not None]
    direction = direction_from_args(args)
    if args.path:
        if given or direction is not None:
            raise OptionError(f"--path gives the targets in its columns; do not give {' or '.join(given or ['--direction'])}")
        return None
    if len(given) != 1:
        raise OptionError("give one target: --target-k KXX,KXY,KYY, --target-lndet V or --direction DEG "
                          "--target-kdir V" + (f" (got {', '.join(given)})" if given else ""))
    if args.target_k is not None:
        kxx, kxy, kyy = parse_floats(args.target_k, 3, "--target-k")
        target = {"kxx": kxx, "kxy": kxy, "kyy": kyy}
    elif args.target_lndet is not None:
        target = {"lndet": parse_floats(args.target_lndet, 1, "--target-lndet")[0]}
    else:
        if direction is None:
            raise OptionError("--target-kdir needs --direction DEG (degrees from the x axis)")
        target = {"direction_deg": direction, "kdir": parse_floats(args.target_kdir, 1, "--target-kdir")[0]}
    if direction is not None and "kdir" not in target:
        raise OptionError("--direction goes with --target-kdir")
    return target


def _read_path(path):
    """Rows of a path file: ``(points (R, 2), target dict of arrays, kind)``."""
    import numpy as np
    try:
        with open(path, newline="") as fh:
            reader = csv.DictReader(fh)
            header = [h.strip() for h in (reader.fieldnames or [])]
            rows = [{k.strip(): v for k, v in row.items() if k is not None} for row in reader]
    except FileNotFoundError:
        raise OptionError(f"--path {path!r}: no such file") from None
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise FileFormatError(f"--path {path}: cannot read it as CSV ({exc})") from None
    kinds = [k for k, cols in PATH_COLUMNS.items() if set(cols) <= set(header)]
    missing = [c for c in ("x", "y") if c not in header]
    if missing or len(kinds) != 1:
        want = "; ".join(", ".join(c) for c in PATH_COLUMNS.values())
        what = f"missing column(s) {', '.join(missing)}" if missing else (
            "no target columns" if not kinds else f"target columns of more than one kind ({', '.join(kinds)})")
        raise FileFormatError(f"--path {path}: {what}; it needs x, y and the target's columns, one of: {want} "
                              f"(header: {', '.join(header) or 'empty'})")
    if not rows:
        raise FileFormatError(f"--path {path}: no rows after the header")
    kind = kinds[0]
    cols = ("x", "y") + PATH_COLUMNS[kind]
    data = {c: np.empty(len(rows)) for c in cols}
    for i, row in enumerate(rows, start=2):
        for c in cols:
            text = (row.get(c) or "").strip()
            try:
                data[c][i - 2] = float(text)
            except ValueError:
                raise FileFormatError(f"--path {path}, line {i}: column {c} is {text!r}, not a number") from None
            if not math.isfinite(data[c][i - 2]):
                raise FileFormatError(f"--path {path}, line {i}: column {c} is {text!r}, not a finite number")
    pts = np.stack([data["x"], data["y"]], axis=1)
    return pts, {c: data[c] for c in PATH_COLUMNS[kind]}, kind


def _result_json(res, target, mech) -> dict:
    return {"design": res.design, "solution": list(res.solution), "x": res.x[0].tolist(),
            "load": [float(v) for v in res.load], "target": target, "reachable": bool(res.reachable[0]),
            "K": res.K[0].tolist(), "lndet": _json_float(res.lndet[0]), "error": _json_float(res.error[0]),
            "preload": res.preload[0].tolist(), "torque": res.torque[0].tolist(),
            "deflection": res.deflection[0].tolist(), "motor": res.motor[0].tolist(),
            "spring_energy": float(res.spring_energy[0])}


def _cmd_preload(args):
    from ..analysis import configure
    target = _target_from_args(args)
    if args.path:
        for option, value in (("--output", args.output), ("--plot", args.plot)):
            if value:
                _check_folder(value, option)
        if args.output:
            from ..io import check_extension
            check_extension(args.output, ("csv",), "the path's output")
        if args.plot:
            from ..viz import figure_format
            figure_format(args.plot)
        if args.at:
            raise OptionError("--path gives the poses in its x, y columns; do not give --at")
    elif args.output or args.plot:
        raise OptionError("--output and --plot go with --path")
    elif not args.at:
        raise OptionError("--at X,Y is needed (or --path FILE.csv)")
    if not (args.jump_threshold > 0):
        raise OptionError(f"--jump-threshold {args.jump_threshold:g} must be a positive number of radians")
    mech = mechanism_from_args(args)
    from ..analysis import require_two_dof
    require_two_dof(mech, "vsmlab preload")
    sol = solution_from_args(args, mech)
    load = load_from_args(args)
    extra = dict(load=load, space=args.preload_space, geometric=args.geometric_stiffness)
    if not args.path:
        import numpy as np
        from ..analysis import preload_for
        x = parse_pair(args.at, "--at")
        cfg = configure(mech, [x], sol, strict=True)
        res = preload_for(cfg, target=target, **extra)
        if not res.valid[0]:
            from ..errors import LoadCapacityError
            raise LoadCapacityError(f"load {list(load)} at pose {list(x)} is beyond what the springs can balance "
                                    "within |gamma| <= gamma_max; reduce the load or choose another pose")
        if np.isnan(res.K[0]).all():
            from ..errors import UnstablePoseError
            raise UnstablePoseError(f"the pose {list(x)} is unstable under load {list(load)} with the geometric term: "
                                    "no admissible preload gives a positive definite K_x, so no stiffness can be "
                                    "commanded there; reduce the load or choose another pose")
        if not res.reachable[0]:
            print(f"vsmlab: note: the target is not reachable at ({x[0]:g}, {x[1]:g}); this is the nearest reachable "
                  f"stiffness (error {res.error[0]:.6g})", file=sys.stderr)
        data = _result_json(res, target, mech)
        if args.format == "json":
            emit(json.dumps(data, indent=1, allow_nan=False) + "\n", None)
        else:
            emit(_text(data, mech), None)
        return 0
    return _run_path(args, mech, sol, extra)


def _text(d, mech) -> str:
    K = d["K"]
    springs = mech.spring_labels
    lines = [f"{d['design']}  solution {'-'.join(map(str, d['solution']))}  at ({d['x'][0]:g}, {d['x'][1]:g})  "
             f"load ({d['load'][0]:g}, {d['load'][1]:g})",
             f"target {json.dumps(d['target'])}: " + ("reached" if d["reachable"] else "NOT reachable, nearest")
             + f" (error {d['error']:.3g})",
             f"K_x = [[{K[0][0]:.6g}, {K[0][1]:.6g}], [{K[1][0]:.6g}, {K[1][1]:.6g}]], ln det K_x = {d['lndet']:.6g}",
             "preload:     " + (", ".join(f"{v:.6g}" for v in d["preload"]) or "(none: no preload space)"),
             "torques:     " + ", ".join(f"{c.label}={t:.6g}" for c, t in zip(mech.actuated, d["torque"])),
             "deflections: " + ", ".join(f"{s}={g:.6g}" for s, g in zip(springs, d["deflection"])),
             "motors:      " + ", ".join(f"{s}={m:.6g}" for s, m in zip(springs, d["motor"])),
             f"spring energy {d['spring_energy']:.6g}"]
    return "\n".join(lines) + "\n"


def _run_path(args, mech, sol, extra):
    import numpy as np
    from ..analysis import configure, preload_path
    from ..io import float_text
    pts, target, kind = _read_path(args.path)
    cfg = configure(mech, pts, sol)
    warn_if_slow([(mech, 1)], 0, extra["load"], extra["geometric"], "this path", quantity="preload",
                 poses=pts.shape[0], cores=1)
    path = preload_path(cfg, target=target, threshold=args.jump_threshold, progress=TqdmProgress(), **extra)
    res = path.result
    springs = mech.spring_labels
    d, v = res.preload.shape[1], res.cocontraction.shape[1]
    head = (["x", "y", *target, "valid", "reachable", "error", "achieved_kxx", "achieved_kxy", "achieved_kyy",
             "achieved_lndet"] + (["achieved_kdir"] if kind == "kdir" else []) + [f"preload_{k + 1}" for k in range(d)]
            + [f"cocontraction_{k + 1}" for k in range(v)] + [f"motor_{s}" for s in springs]
            + [f"deflection_{s}" for s in springs] + ["spring_energy", "jump", "jumped"])
    achieved = None
    if kind == "kdir":
        from ..analysis import directional_stiffness
        achieved = directional_stiffness(res.K, target["direction_deg"])
    lines = [",".join(head)]
    for i in range(pts.shape[0]):
        cells = [pts[i, 0], pts[i, 1], *(target[c][i] for c in target)]
        row = [float_text(c) for c in cells] + [str(bool(res.valid[i])).lower(), str(bool(res.reachable[i])).lower()]
        nums = [res.error[i], res.K[i, 0, 0], res.K[i, 0, 1], res.K[i, 1, 1], res.lndet[i]]
        nums += [achieved[i]] if achieved is not None else []
        nums += [*res.preload[i], *res.cocontraction[i], *res.motor[i], *res.deflection[i], res.spring_energy[i],
                 path.jump[i]]
        lines.append(",".join(row + [float_text(c) for c in nums] + [str(bool(path.jumped[i])).lower()]))
    text = "\n".join(lines) + "\n"
    if args.plot:
        from ..viz import path_figure, save_figure
        s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))]
        if kind == "K":
            ach = np.stack([res.K[:, 0, 0], res.K[:, 0, 1], res.K[:, 1, 1]], axis=1)
            tgt = np.stack([target["kxx"], target["kxy"], target["kyy"]], axis=1)
            label = "kxx, kxy, kyy"
        elif kind == "lndet":
            ach, tgt, label = res.lndet[:, None], target["lndet"][:, None], "ln det K_x"
        else:
            ach, tgt, label = achieved[:, None], target["kdir"][:, None], "k_d"
        fig = path_figure(s, res.motor, [f"motor {s_}" for s_ in springs], ach, tgt, target_label=label,
                          jumps=path.jumped, reachable=res.reachable | ~res.valid,
                          title=f"{mech.name}, solution {'-'.join(map(str, sol))}: preload along {os.path.basename(args.path)}")
    from ..io import atomic_group
    with atomic_group():  # the rows and the plot: both or neither
        if args.plot:
            save_figure(fig, args.plot, dpi=args.dpi)
        emit(text, args.output, quiet=True)
    if args.output:
        print(f"wrote {args.output}", file=sys.stderr)
    if args.plot:
        print(f"wrote {args.plot}", file=sys.stderr)
    out = int(np.sum(~res.valid))
    if out:
        print(f"vsmlab: warning: {out} of {pts.shape[0]} path rows are outside the workspace (or the springs cannot "
              "hold the load there): flagged valid=false, left empty; the other rows are computed", file=sys.stderr)
    unreachable = int(np.sum(res.valid & ~res.reachable))
    if unreachable:
        print(f"vsmlab: note: the target is not reachable at {unreachable} rows (reachable=false: the nearest "
              "reachable stiffness)", file=sys.stderr)
    if np.any(path.jumped):
        print(f"vsmlab: note: the solution jumps (a spring deflection changes by more than {path.threshold:g} rad) at "
              f"{int(np.sum(path.jumped))} rows (jumped=true)", file=sys.stderr)
    return 0


# --------------------------------------------------------------------------------------------------
# registration
# --------------------------------------------------------------------------------------------------
def register(sub) -> None:
    """Add the ``reach`` and ``preload`` sub-commands to an argparse sub-parsers object."""
    p = sub.add_parser("reach", help="the reachable stiffness ellipses at a pose: min and max of k_d by direction",
                       description="The envelope of the stiffness ellipses the preload can reach at one pose: for "
                       "every direction the certified min and max over the preload of k_d = d^T K_x d, drawn as "
                       "two closed curves (the hull of every reachable ellipse, and the set inside all of them), "
                       "with a sample of reachable ellipses and k_d against the direction.  On a platform: "
                       "k_d = d^T K_X d for translations d = (cos a, sin a, 0) at the pose's orientation, and the "
                       "ellipses of K_X's translational block.")
    add_pose_args(p, at_help="end-effector position; for a platform X,Y,PHI, the centre and the orientation in "
                  "degrees", platform=True)
    p.add_argument("--directions", type=int, default=180, metavar="D",
                   help="directions in [0, 180) degrees (default 180)")
    p.add_argument("--output", metavar="FILE", default="reach.png", help="picture: .png, .svg or .pdf (default reach.png)")
    p.add_argument("--data", metavar="FILE.csv",
                   help="also write the numbers: direction_deg, kdir_min, kdir_max, their certified bounds, certified")
    add_dpi_arg(p)
    p.set_defaults(func=_cmd_reach)

    p = sub.add_parser("preload", help="the preload that gives a target stiffness at a pose, or along a path",
                       description="The preload (and VIA co-contractions) that give a target stiffness: the joint "
                       "torques, spring deflections, motor positions (SEA: q - gamma; VIA: q - gamma_1 and "
                       "q + gamma_2), the achieved K_x and the error.  An unreachable target gives the nearest "
                       "reachable stiffness (log-Euclidean distance for K_x, absolute difference for a scalar); "
                       "where many preloads hit it, the one of least stored spring energy (along a --path: the one "
                       "nearest to the previous row; motor positions unwrapped along the path).")
    add_pose_args(p, at_help="end-effector position (not with --path)", required=False)
    p.add_argument("--target-k", metavar="KXX,KXY,KYY", help="target K_x (symmetric positive definite)")
    p.add_argument("--target-lndet", metavar="V", help="target ln det K_x")
    p.add_argument("--target-kdir", metavar="V", help="target k_d along --direction")
    add_direction_arg(p, "with --target-kdir: the direction of k_d = d^T K_x d")
    p.add_argument("--path", metavar="FILE.csv",
                   help="a path: columns x, y and the target's (kxx,kxy,kyy, or lndet, or direction_deg,kdir); "
                   "every row continues from the previous one (the preload nearest to the previous row's)")
    p.add_argument("--output", metavar="FILE.csv", help="with --path: write the rows here (default stdout)")
    p.add_argument("--plot", metavar="FILE", help="with --path: plot the motor positions and the achieved against the "
                   "target stiffness (.png, .svg, .pdf)")
    p.add_argument("--jump-threshold", type=float, default=0.2, metavar="RAD",
                   help="with --path: a spring deflection change between rows above this is reported as a jump "
                   "(default 0.2)")
    p.add_argument("--format", choices=("text", "json"), default="text", help="at a pose: text (default) or json")
    add_dpi_arg(p)
    p.set_defaults(func=_cmd_preload)
