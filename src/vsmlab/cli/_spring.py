"""``vsmlab spring fit``: a monotone (or stiffening) spring law fitted to noisy measurements, its residuals.

The fit is :func:`vsmlab.io.fit_spring_csv` (:func:`vsmlab.model.fit_spring`); this module checks the options and
the output paths before the fit, prints the summary, and writes the law (CSV) and the figure all or none.
"""

from __future__ import annotations

import sys

from ..errors import OptionError
from ._options import add_dpi_arg, check_output

__all__ = ["register"]


def _cmd_fit(args):
    from ..io import atomic_group
    if args.output:
        check_output(args.output, "--output", ("csv",), "a spring law")
    if args.plot:
        from ..viz import FIGURE_FORMATS
        check_output(args.plot, "--plot", FIGURE_FORMATS, "a figure")
    if args.pieces is not None and args.pieces < 1:
        raise OptionError(f"--pieces {args.pieces} must be a positive whole number (spline pieces)")
    if args.gamma_max is not None and not args.gamma_max > 0:
        raise OptionError(f"--gamma-max {args.gamma_max:g} must be a positive deflection (rad)")
    from ..io import fit_spring_csv, write_spring_csv
    fit = fit_spring_csv(args.data, stiffening=args.stiffening, pieces=args.pieces, gamma_max=args.gamma_max)
    law = fit.law
    lines = [
        f"{fit.kind} fit of {args.data}: {fit.gamma.size} samples, {fit.pieces} spline piece"
        f"{'s' if fit.pieces != 1 else ''} on [0, {law.gamma_max:.6g}] (pieces chosen "
        f"{'by --pieces' if args.pieces else 'by BIC'})",
        f"residuals (torque - fit): RMS {fit.rms:.6g}, max |r| {fit.max_residual:.6g}",
        f"fitted law: s'(0) = {float(law.stiffness([0.0])[0]):.6g}, s(gamma_max) = {law.torque_max:.6g}, stiffness "
        + ("non-decreasing in |deflection|" if law.is_stiffening else "not monotone in |deflection|"),
    ]
    sys.stdout.write("\n".join(lines) + "\n")
    if not law.is_stiffening:
        print("vsmlab: warning: the fitted stiffness is not monotone in |deflection|, so the minimum stiffness of a "
              "mechanism with this law is not at zero preload (the certified branch and bound handles it, more "
              "slowly); --stiffening fits a stiffness that grows with |deflection|", file=sys.stderr)
    fig = None
    if args.plot:
        from ..viz import spring_fit_figure
        fig = spring_fit_figure(fit)
    with atomic_group():  # the law and the figure: both or neither
        if args.output:
            write_spring_csv(law, args.output, comment=f"fitted by vsmlab spring fit{' --stiffening' if args.stiffening else ''}"
                             f" from {args.data}: residual RMS {fit.rms:.6g}, max {fit.max_residual:.6g}")
        if fig is not None:
            from ..viz import save_figure
            save_figure(fig, args.plot, dpi=args.dpi)
    for path in (args.output, args.plot):
        if path:
            print(f"wrote {path}", file=sys.stderr)
    return 0


def register(sub):
    """Add the ``spring`` sub-command (with ``spring fit``) to an argparse sub-parsers object."""
    p = sub.add_parser("spring", help="spring laws from measurements: spring fit DATA.csv",
                       description="Spring laws from measurements.")
    ssub = p.add_subparsers(dest="spring_command", metavar="ACTION", parser_class=type(p))
    p.set_defaults(func=lambda args: (p.print_help(), 0)[1])
    f = ssub.add_parser("fit", help="fit an odd, strictly increasing (or stiffening) law to noisy measurements",
                        description="Fit an odd, strictly increasing spring law to measured deflections and torques "
                        "(a CSV of two columns, deflection in rad and torque, any order, one-sided or both signs, "
                        "not necessarily monotone): a least-squares spline whose stiffness is kept positive (and, "
                        "with --stiffening, non-decreasing in |deflection|), the number of pieces chosen by BIC. "
                        "Prints the residuals; --output writes the law as a spring CSV that mechanism files and "
                        "every command read back unchanged (or put fit = \"monotone\" next to csv = in the file).")
    f.add_argument("data", metavar="DATA.csv", help="measurements: deflection (rad), torque; optional header")
    f.add_argument("--stiffening", action="store_true",
                   help="also make the stiffness non-decreasing in |deflection| (the minimum stiffness is then at "
                   "zero preload, and the fast exact optimiser applies)")
    f.add_argument("--pieces", type=int, metavar="N", help="spline pieces (default: chosen by BIC, at most 14)")
    f.add_argument("--gamma-max", type=float, metavar="G",
                   help="largest deflection of the law (default the largest measured |deflection|)")
    f.add_argument("--output", metavar="LAW.csv", help="write the fitted law (gamma, torque, stiffness columns)")
    f.add_argument("--plot", metavar="FIT.png", help="plot the data, the fit, its stiffness and the residuals "
                   "(.png, .svg or .pdf)")
    add_dpi_arg(f)
    f.set_defaults(func=_cmd_fit)
