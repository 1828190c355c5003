"""Options shared by the sub-commands, each declared once, and the parsing of their values.

Every ``add_*`` function adds one option (or one group of options that belong together) to an argparse
parser; the matching ``*_from_args`` function turns the parsed text into library values, raising
:class:`~vsmlab.errors.OptionError` with a message that names the option and what is allowed.
"""

from __future__ import annotations

import argparse
import importlib.util
import math
import os
import re
import sys

# Names only, from the dependency-free bottom layer: building the parser (--help, --version) imports no NumPy.
# The library itself (vsmlab.model, vsmlab.io, vsmlab.analysis) is imported where a command runs.
from .._constants import DEFAULT_GEOMETRY, DEFAULT_RESOLUTION, DESIGN_IDS, PRELOAD_SPACES
from .._shared import duration_text
from ..errors import MissingDependencyError, OptionError

__all__ = ["Parser", "DEFAULT_GEOMETRY_TEXT", "parse_floats", "parse_geometry", "parse_pair", "emit",
           "add_design_args", "mechanism_from_args", "add_solution_arg", "solution_from_args", "add_pose_args", "add_cluster_args", "scheduler_from_args",
           "add_preload_space_arg", "add_resolution_arg", "add_dpi_arg", "require_extra", "add_load_args", "add_computation_args",
           "load_from_args", "warn_if_slow", "slow_seconds", "SLOW_SECONDS", "add_direction_arg", "direction_from_args", "check_folder", "check_output",
           "warn_if_not_stiffening",
           "add_platform_args", "orientation_from_args", "parse_degrees", "parse_at", "platform_text"]

#: The default of every ``--geometry`` option, as text: the paper's geometry A.
DEFAULT_GEOMETRY_TEXT = ",".join(f"{v:g}" for v in DEFAULT_GEOMETRY)


class Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line on stderr and exit status 2.

    Values that start with a minus and a digit (``--at -0.4,0.1``, ``--geometry -1,1,1``) are values, not
    options: argparse's own test accepts only single negative numbers, not comma-separated lists.
    """

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = re.compile(r"^-\.?\d")

    def error(self, message):
        if "expected one argument" in message:  # a value that argparse still took for an option
            message += " (attach a value that starts with '-' with '=', e.g. --at=-0.5,0.1)"
        self.exit(2, f"vsmlab: error: {message} (see '{self.prog} --help')\n")


# --------------------------------------------------------------------------------------------------
# values
# --------------------------------------------------------------------------------------------------
def parse_floats(text: str, n: int, what: str) -> tuple:
    """``"a,b,..."`` -> a tuple of ``n`` finite floats (``;`` also separates).

    Raises
    ------
    OptionError
        Naming ``what`` (the option) unless there are exactly ``n`` finite numbers.
    """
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
    r, l, e = parse_floats(text, 3, "--geometry")
    for name, v in (("r", r), ("l", l), ("e", e)):
        if v <= 0:
            raise OptionError(f"--geometry {text!r}: {name}={v:g} must be positive")
    return r, l, e


def parse_pair(text, what: str) -> tuple:
    """``"X,Y"`` -> ``(x, y)``."""
    return parse_floats(text, 2, what)


def check_folder(path, option: str) -> None:
    """An :class:`~vsmlab.errors.OptionError` naming ``option`` unless a file can be written at ``path``: its
    folder exists and is writable, and ``path`` is not a folder (:func:`vsmlab.io.check_writable`)."""
    from ..io import check_writable
    check_writable(path, option)


def check_output(path, option: str, allowed, what: str) -> str:
    """Check an output file before any work: its extension (one of ``allowed``) and that it can be written.

    Returns
    -------
    ext : str
        The extension, as :func:`vsmlab.io.check_extension` returns it (lower case, no dot).

    Raises
    ------
    OptionError
        From :func:`~vsmlab.io.check_extension` (naming what is allowed) or :func:`~vsmlab.io.check_writable`
        (naming ``option``).
    """
    from ..io import check_extension, check_writable
    ext = check_extension(path, allowed, what)
    check_writable(path, option)
    return ext


def emit(text: str, output: str | None, *, quiet: bool = False) -> None:
    """Write ``text`` to the file ``output`` atomically (and, unless ``quiet``, say so on stderr), or to stdout."""
    if output:
        from ..io import atomic_write
        with atomic_write(output) as fh:
            fh.write(text)
        if not quiet:
            print(f"wrote {output}", file=sys.stderr)
    else:
        sys.stdout.write(text)


def warn_if_not_stiffening(mech) -> None:
    """One warning line on stderr per distinct law whose stiffness is not monotone in |deflection|.

    For such a law the minimum Cartesian stiffness is not at zero preload, so the exact optimiser does not
    apply and the certified path runs instead (slower: closed forms cone by cone without a load, SPEC section 10,
    and the branch and bound where they leave a pose open or under a load); a measured law can be made
    stiffening with ``fit = "stiffening"`` (or ``vsmlab spring fit --stiffening``).
    """
    import numpy as np
    laws = []
    for c in mech.actuated:
        law = c.joint.spring
        if not law.is_stiffening and law not in laws:
            laws.append(law)
    for law in laws:
        g = np.linspace(0.0, float(law.gamma_max), 2049)
        k = np.asarray(law.stiffness(g), dtype=float)
        i = int(np.argmax(np.diff(k) < 0.0))
        hint = (" (a stiffening fit: fit = \"stiffening\" in the file, or vsmlab spring fit --stiffening)"
                if law.kind == "measured" else "")
        print(f"vsmlab: warning: the stiffness of the spring law {law.describe()} is not monotone in |deflection| "
              f"(it falls after gamma = {g[i]:.3g}), so the minimum stiffness is not at zero preload; the certified "
              f"path handles it (without a load by closed forms, else by the branch and bound), more slowly{hint}",
              file=sys.stderr)


# --------------------------------------------------------------------------------------------------
# options
# --------------------------------------------------------------------------------------------------
def add_design_args(p, *, with_design: bool = True) -> None:
    """The positional design id, ``--mechanism FILE`` and ``--geometry R,L,E`` of a one-mechanism command."""
    if with_design:
        p.add_argument("design", nargs="?", help=f"design id, one of: {', '.join(DESIGN_IDS)}")
    p.add_argument("--mechanism", metavar="FILE.toml", help="a user-defined mechanism file instead of a design id")
    p.add_argument("--geometry", metavar="R,L,E", default=None,
                   help=f"link lengths r, l and base radius e of a paper design (default {DEFAULT_GEOMETRY_TEXT}); "
                   "a mechanism file sets its own")


def mechanism_from_args(args):
    """The mechanism named by ``design`` or ``--mechanism`` (see :func:`add_design_args`), with ``--platform``
    and ``--characteristic-length`` (see :func:`add_platform_args`)."""
    platform = platform_from_args(args)
    if getattr(args, "mechanism", None):
        if getattr(args, "design", None):
            raise OptionError("give either a design id or --mechanism FILE, not both")
        if getattr(args, "geometry", None) is not None:
            raise OptionError("--geometry sets the lengths of a paper design; a --mechanism file has its own "
                              "(edit the file, or scale it with vsmlab sweep --mechanism)")
        if platform:
            raise OptionError("--platform puts a paper design on a platform; a --mechanism file sets its own "
                              "(platform = {radius = A} in the file)")
        from ..io import load_mechanism
        mech = load_mechanism(args.mechanism)
        warn_if_not_stiffening(mech)
        return with_characteristic_length(mech, args)
    if not getattr(args, "design", None):
        raise OptionError(f"a design id is needed, one of: {', '.join(DESIGN_IDS)} (or --mechanism FILE)")
    from ..model import design
    r, l, e = parse_geometry(args.geometry or DEFAULT_GEOMETRY_TEXT)
    return with_characteristic_length(design(args.design, r=r, l=l, e=e, platform=platform), args)


# --------------------------------------------------------------------------------------------------
# platforms (issue 15): --platform A, --orientation DEG, --characteristic-length L, --at X,Y,PHI
# --------------------------------------------------------------------------------------------------
def add_platform_args(p, *, orientation: bool = True) -> None:
    """``--platform A`` and ``--characteristic-length L``; with ``orientation``, ``--orientation DEG`` too."""
    p.add_argument("--platform", metavar="A",
                   help="attach the legs of a paper design to a platform of radius A (pose x, y, phi; 3 DOF; "
                   "designs with at least 3 actuated joints); default none, the paper's point end-effector")
    if orientation:
        p.add_argument("--orientation", metavar="DEG",
                       help="the platform's orientation phi in degrees: the constant-orientation workspace "
                       "there (default 0)")
    p.add_argument("--characteristic-length", metavar="L",
                   help="the length L of a platform's condition index 1/cond(A'^T A'), A' = A diag(1, 1, 1/L) "
                   "(default the platform radius)")


def parse_degrees(text, what: str) -> float:
    """An angle in degrees as a finite float (an :class:`OptionError` naming ``what`` otherwise)."""
    try:
        value = float(text)
    except (TypeError, ValueError):
        raise OptionError(f"{what} {text!r} must be a number of degrees") from None
    if not math.isfinite(value):
        raise OptionError(f"{what} {text!r} must be a finite number of degrees")
    return value


def platform_from_args(args) -> float:
    """``--platform`` as a radius >= 0 (0 when not given)."""
    text = getattr(args, "platform", None)
    if text is None:
        return 0.0
    try:
        a = float(text)
    except ValueError:
        raise OptionError(f"--platform {text!r} must be a platform radius, a positive number (e.g. 0.1)") from None
    if not math.isfinite(a) or a < 0:
        raise OptionError(f"--platform {text!r} must be a platform radius, a positive finite number (e.g. 0.1)")
    return a


def with_characteristic_length(mech, args):
    """``mech`` with the ``--characteristic-length`` of the command line (a platform mechanism only)."""
    text = getattr(args, "characteristic_length", None)
    if text is None:
        return mech
    try:
        length = float(text)
    except ValueError:
        length = math.nan
    if not (math.isfinite(length) and length > 0):
        raise OptionError(f"--characteristic-length {text!r} must be a positive finite length (e.g. 0.1)")
    if mech.platform is None:
        raise OptionError("--characteristic-length applies to a platform (give --platform A, or a mechanism file "
                          "with a platform)")
    return mech.with_platform(characteristic_length=length)


def orientation_from_args(args, mechanisms) -> float:
    """``--orientation`` in radians (0 when not given); an error unless some mechanism has a platform."""
    text = getattr(args, "orientation", None)
    if text is None:
        return 0.0
    deg = parse_degrees(text, "--orientation")
    if not any(m.platform is not None for m in mechanisms):
        raise OptionError("--orientation applies to a platform; give --platform A (or a mechanism file with a "
                          "platform)")
    return math.radians(deg)


def parse_at(text, mech, what: str = "--at") -> tuple:
    """``--at``: ``X,Y`` for a point end-effector, ``X,Y,PHI`` (PHI in degrees) for a platform.

    Returns
    -------
    pose : tuple of float
        ``(x, y)`` or ``(x, y, phi)`` with ``phi`` in radians.
    shown : tuple of float
        As given on the command line (``phi`` in degrees), for output.
    """
    if mech.platform is None:
        parts = [p for p in str(text).replace(";", ",").split(",") if p.strip() != ""]
        if len(parts) == 3:
            raise OptionError(f"{what} {text!r}: {mech.name} has a point end-effector, so a pose is X,Y (a third "
                              "value, an orientation, needs a platform: --platform A)")
        x = parse_floats(text, 2, what)
        return x, x
    parts = [p for p in str(text).replace(";", ",").split(",") if p.strip() != ""]
    if len(parts) != 3:
        raise OptionError(f"{what} {text!r} must be X,Y,PHI for a platform mechanism: the centre and the "
                          "orientation in degrees (e.g. 0.05,-0.03,10)")
    x, y, deg = parse_floats(text, 3, what)
    return (x, y, math.radians(deg)), (x, y, deg)


def platform_text(mech, orientation: float | None = None) -> str:
    """``platform a=0.1, L=0.1, phi=30 deg`` for titles; empty for a point end-effector."""
    if mech.platform is None:
        return ""
    out = f"platform a={mech.platform_radius:g}"
    if mech.characteristic_length != mech.platform_radius:
        out += f", L={mech.characteristic_length:g}"
    if orientation is not None:
        out += f", phi={math.degrees(orientation):g} deg"
    return out


def add_solution_arg(p) -> None:
    """``--solution S1,S2,...``: one kinematic solution."""
    p.add_argument("--solution", metavar="S1-S2-...",
                   help="kinematic solution, an elbow 1 or 2 per leg, leg 1 first: 1-2-1 (as vsmlab writes it; "
                   "1,2,1, 121 and [1,2,1] work too); default all 1")


def solution_from_args(args, mech) -> tuple:
    """The ``--solution`` of ``mech`` (default all 1), in any form :func:`~vsmlab.model.parse_solution` reads."""
    if args.solution is None:
        return tuple([1] * mech.n_legs)
    from ..model import parse_solution
    return parse_solution(args.solution, mech.n_legs)


def add_pose_args(p, *, at_help: str, required: bool = True, platform: bool = False) -> None:
    """What a command at one pose takes, in this order: the mechanism (:func:`add_design_args`), its
    ``--solution``, ``--at X,Y`` (``required`` or not), with ``platform`` :func:`add_platform_args` without
    ``--orientation`` (``--at`` has it), then :func:`add_load_args` and ``--preload-space``."""
    add_design_args(p)
    add_solution_arg(p)
    p.add_argument("--at", metavar="X,Y", required=required, help=at_help)
    if platform:
        add_platform_args(p, orientation=False)
    add_load_args(p)
    add_preload_space_arg(p)


def add_cluster_args(p, *, metavar: str, scheduler_help: str) -> None:
    """``--scheduler`` (``serial`` or a Dask scheduler's address; what the default is, ``scheduler_help`` says)
    and ``--workers N`` of a local cluster: the Dask options of ``sweep`` and ``synthesize``."""
    p.add_argument("--scheduler", metavar=metavar, help=scheduler_help)
    p.add_argument("--workers", type=int, metavar="N", help="worker processes of the local cluster (default: cores)")


def scheduler_from_args(args):
    """The ``--scheduler`` of :func:`add_cluster_args` (None, ``"serial"`` or an address), with ``--workers``
    checked: an :class:`~vsmlab.errors.OptionError` for an address without ``://`` or fewer than one worker."""
    scheduler = args.scheduler
    if scheduler is not None and scheduler != "serial" and "://" not in scheduler:
        raise OptionError(f"--scheduler {scheduler!r} must be an address such as tcp://host:8786, or serial")
    if args.workers is not None and args.workers < 1:
        raise OptionError(f"--workers {args.workers} must be a positive integer")
    return scheduler


def add_preload_space_arg(p) -> None:
    """``--preload-space consistent|paper``."""
    p.add_argument("--preload-space", choices=PRELOAD_SPACES, default="consistent",
                   help="ker(A^T) (consistent, default) or the paper's ker(J)")


def add_resolution_arg(p, *, default: int = DEFAULT_RESOLUTION, what: str = "grid points per axis") -> None:
    """``--resolution N``."""
    p.add_argument("--resolution", type=int, default=default, metavar="N", help=f"{what} (default {default})")


def add_dpi_arg(p) -> None:
    """``--dpi N`` of PNG output."""
    p.add_argument("--dpi", type=int, default=150, help="resolution of PNG output (default 150)")


def require_extra(module: str, *, command: str, what: str, extra: str) -> None:
    """Fail in one line, before any work, if the optional dependency ``module`` is not installed.

    Raises
    ------
    MissingDependencyError
        ``vsmlab COMMAND needs WHAT: pip install "vsmlab[EXTRA]"``.
    """
    try:
        found = importlib.util.find_spec(module) is not None
    except (ImportError, ValueError):
        found = False
    if not found:
        raise MissingDependencyError(f'vsmlab {command} needs {what}: pip install "vsmlab[{extra}]"')


def add_load_args(p) -> None:
    """``--load FX,FY`` and ``--geometric-stiffness``."""
    p.add_argument("--load", metavar="FX,FY", help="external force on the end-effector (default none); on a "
                   "platform also FX,FY,MZ with a moment MZ")
    p.add_argument("--geometric-stiffness", action="store_true",
                   help="include the load-dependent term sum_j tau_j H_j (off, as in the paper)")


def add_computation_args(p) -> None:
    """What a computation over workspaces takes: ``--resolution``, ``--preload-space``, the load options."""
    add_resolution_arg(p)
    add_preload_space_arg(p)
    add_load_args(p)


def add_direction_arg(p, what: str = "the direction of k_d = d^T K_x d") -> None:
    """``--direction DEG``: a direction in degrees from the x axis."""
    p.add_argument("--direction", metavar="DEG", help=f"{what}, in degrees from the x axis (e.g. 30)")


def direction_from_args(args):
    """The ``--direction`` as a finite float, or None."""
    text = getattr(args, "direction", None)
    if text is None:
        return None
    try:
        value = float(text)
    except ValueError:
        raise OptionError(f"--direction {text!r} must be a number of degrees from the x axis") from None
    if not math.isfinite(value):
        raise OptionError(f"--direction {text!r} must be a finite number of degrees from the x axis (e.g. 30)")
    return value


def load_from_args(args, dof: int = 2):
    """The ``--load`` as finite floats, or None: ``FX,FY``; for a platform (``dof = 3``) also ``FX,FY,MZ``."""
    text = getattr(args, "load", None)
    if not text:
        return None
    if dof == 3 and len([p for p in str(text).replace(";", ",").split(",") if p.strip()]) == 3:
        return parse_floats(text, 3, "--load")
    return parse_pair(text, "--load")


#: Runs expected to take longer than this many seconds say so before they start (and show a progress bar on a
#: terminal).  The environment variable ``VSMLAB_SLOW_SECONDS`` sets another threshold (0: every estimate).
SLOW_SECONDS = 5.0


def slow_seconds() -> float:
    """The threshold of :func:`warn_if_slow`: ``VSMLAB_SLOW_SECONDS`` if set to a number >= 0, else
    :data:`SLOW_SECONDS`."""
    text = os.environ.get("VSMLAB_SLOW_SECONDS")
    try:
        value = float(text) if text is not None else SLOW_SECONDS
    except ValueError:
        return SLOW_SECONDS
    return value if math.isfinite(value) and value >= 0 else SLOW_SECONDS


def warn_if_slow(mechanisms, resolution: int, load, geometric: bool, what: str = "this run", *,
                 quantity: str | None = None, cells: int | None = None, poses: int | None = None,
                 cores: int | None = None, times: int = 1) -> None:
    """One line on stderr when a run will take long (over :func:`slow_seconds`): what it runs, why, how long.

    The estimate is the optimiser's cost model (:func:`vsmlab.analysis.certified.estimate_seconds`); this
    only words it.

    Parameters
    ----------
    mechanisms, resolution, load, geometric, quantity, cells, poses, cores
        As :func:`~vsmlab.analysis.certified.estimate_seconds`, which they are passed to.
    what : str
        What is computed, for the message.
    times : int, optional
        How many times the estimated work runs (the geometries of a sweep, at one geometry's estimate).
    """
    from ..analysis.certified import estimate_seconds

    cost = estimate_seconds(mechanisms, resolution, load, geometric, quantity=quantity, cells=cells, poses=poses,
                            cores=cores)
    if cost.compile_needed:
        print(f"vsmlab: note: compiling the certified optimiser's kernels first (about "
              f"{_duration(cost.compile_seconds)}, once: Numba caches them; `make install` does it ahead)",
              file=sys.stderr)
    seconds = cost.seconds * max(1, int(times))
    if seconds > slow_seconds():
        n = (cost.poses + cost.exact_poses) * max(1, int(times))
        on = f"on {cost.cores} core{'s' if cost.cores > 1 else ''}"
        if quantity is not None:
            how = (_QUANTITY_WORDS[quantity] if quantity == "preload" else
                   f"the certified range of {_QUANTITY_WORDS.get(quantity, quantity)} over the preload") + (
                f" ({cost.reason})" if cost.reason else "")
        elif cost.poses:
            how = f"the certified branch and bound ({cost.reason})"
        else:
            how = "the exact path"
        tables = cost.table_seconds
        extra = f", {tables:.2g} s of them tabulating the VIA's spring law once" if tables else ""
        print(f"vsmlab: note: {what} takes {how} at about {n:,} pose{'s' if n != 1 else ''}: expect about "
              f"{_duration(seconds)} {on}"
              f"{extra}", file=sys.stderr)


#: How the note of :func:`warn_if_slow` names a directional quantity.
_QUANTITY_WORDS = {"kdir": "k_d", "lambda-min": "lambda_min", "lambda-max": "lambda_max",
                   "anisotropy": "the anisotropy lambda_max / lambda_min",
                   "preload": "the search for the preload of the target"}


_duration = duration_text  # the one wording of an estimated duration, shared with the synthesis's estimate
