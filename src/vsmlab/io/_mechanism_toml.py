"""User-defined mechanisms and measured springs from files: TOML mechanism files and CSV spring laws.

A mechanism file (TOML, read with :mod:`tomllib`) lists the legs and the spring law of every actuated
joint.  Laws are built-in ones with their parameters (:func:`vsmlab.model.spring_from_spec`) or measured
ones from a CSV of deflection and torque, interpolated monotonically by
:class:`~vsmlab.model.MeasuredSpring` (SciPy's PCHIP).  A law can be named once in ``[springs]`` and
referred to by name, or given inline::

    name = "3R^RR"                       # optional, default: the file name without .toml
    spring = "paper"                     # optional default law of every actuated joint

    [springs.paper]                      # named laws
    kind = "sine-cubic"                  # one of: sine-cubic (paper), linear, cubic, exponential, measured
    a = 5.0
    b = 1.0
    gamma_max = 3.141592653589793

    [springs.bench]
    kind = "measured"
    csv = "paper_spring.csv"             # path relative to this file; or gamma = [...] and torque = [...]
                                         # (and stiffness = [...], the slopes: a fit's exact samples)

    [springs.noisy]
    kind = "measured"
    csv = "bench_measurements.csv"       # noisy measurements, any order
    fit = "monotone"                     # fitted: odd, strictly increasing ("stiffening": s' also rises)

    [[legs]]                             # one table per leg, in order
    base = [0.0, 0.5]                    # base joint position [x, y]
    r = 0.5                              # proximal link length
    l = 0.25                             # distal link length
    base_joint = "sea"                   # passive, sea or via
    elbow_joint = "passive"
    base_spring = "bench"                # law of an actuated joint: a name from [springs] or an inline table

A platform (SPEC section 12; 3 degrees of freedom, at least 3 actuated joints) is one more top-level key::

    platform = {radius = 0.1}            # p_i = a (cos alpha_i, sin alpha_i), alpha_i the angle of base i
    platform = {points = [[0.0, 0.1], [-0.087, -0.05], [0.087, -0.05]]}   # or explicit p_i, one per leg
                                         # (in the platform frame); optional characteristic_length = L

Every problem is a :class:`~vsmlab.errors.FileFormatError` whose message names the file, the key and what was
expected.
"""

from __future__ import annotations

import math
import os
import tomllib

import numpy as np

from ..errors import FileFormatError, VsmlabError
from ..model import (FIT_KINDS, SEA, SPRING_KINDS, VIA, CallableSpring, Leg, Mechanism, MeasuredSpring, Passive,
                     Platform, SpringLaw, fit_spring, joint_from_name, paper_spring, spring_from_spec)
from ._atomic import atomic_write
from ._spring_csv import load_spring_csv

__all__ = ["load_mechanism", "dump_mechanism", "mechanism_to_toml", "mechanism_from_dict"]

_TOP_KEYS = ("name", "description", "spring", "springs", "legs", "platform")
_PLATFORM_KEYS = ("radius", "points", "characteristic_length")
_LEG_KEYS = ("base", "r", "l", "base_joint", "elbow_joint", "base_spring", "elbow_spring")
_JOINTS = ("passive", "sea", "via")


def _type_name(value) -> str:
    """The TOML type of a parsed value in words (``"a table"``, ``"an array"``, ...), for messages."""
    return {bool: "a boolean", int: "an integer", float: "a number", str: "a string", list: "an array",
            dict: "a table"}.get(type(value), type(value).__name__)


class _Where:
    """Builds error messages that name the file and the key."""

    def __init__(self, path):
        self.path = os.fspath(path)

    def error(self, key: str, expected: str, value=None, *, got: bool = True) -> FileFormatError:
        """``FileFormatError("PATH: KEY: EXPECTED, got VALUE (TYPE)")``; without ``got`` the value is left out."""
        msg = f"{self.path}: {key}: {expected}"
        if got:
            msg += f", got {value!r} ({_type_name(value)})"
        return FileFormatError(msg)


def _number(where, key, value, *, positive=False) -> float:
    """``value`` as a float if it is a finite (and, with ``positive``, positive) number, else an error."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise where.error(key, "expected a positive number" if positive else "expected a finite number", value)
    if positive and value <= 0:
        raise where.error(key, "expected a positive number", value)
    return float(value)


def _spring_from_table(where, key, table, base_dir) -> SpringLaw:
    """The law of a spring table (built-in kind with parameters, or measured from CSV or inline arrays)."""
    if not isinstance(table, dict):
        raise where.error(key, "expected a spring table (kind = ..., parameters)", table)
    if "kind" not in table:
        raise where.error(key, f"missing key 'kind' (one of: {', '.join(sorted(SPRING_KINDS))})", got=False)
    kind = table["kind"]
    if not isinstance(kind, str) or kind not in SPRING_KINDS:
        raise where.error(f"{key}.kind", f"expected one of {', '.join(sorted(SPRING_KINDS))}", kind)
    spec = dict(table)
    if kind == "measured":
        allowed = {"kind", "csv", "gamma", "torque", "stiffness", "gamma_max", "fit"}
        unknown = sorted(set(spec) - allowed)
        if unknown:
            raise where.error(key, f"unknown key(s) {', '.join(unknown)} for a measured spring; allowed: "
                              "kind, csv (a file) or gamma and torque (arrays; stiffness, slopes, optional), "
                              "gamma_max, fit (\"monotone\" or \"stiffening\")", got=False)
        gmax = spec.get("gamma_max")
        if gmax is not None:
            gmax = _number(where, f"{key}.gamma_max", gmax, positive=True)
        fit = spec.get("fit")
        if fit is not None and fit not in FIT_KINDS:
            raise where.error(f"{key}.fit", "expected \"monotone\" (fit an odd, strictly increasing law to the "
                              "measurements) or \"stiffening\" (also a stiffness non-decreasing in |deflection|)",
                              fit)
        if fit is not None and "stiffness" in spec:
            raise where.error(key, "give fit (measurements to fit) or stiffness (the slopes of exact samples), "
                              "not both", got=False)
        if "csv" in spec:
            if "gamma" in spec or "torque" in spec or "stiffness" in spec:
                raise where.error(key, "give either csv or gamma and torque, not both", got=False)
            rel = spec["csv"]
            if not isinstance(rel, str) or not rel:
                raise where.error(f"{key}.csv", "expected a path (string) relative to the mechanism file", rel)
            csv_path = os.path.normpath(os.path.join(base_dir, rel))
            try:
                return load_spring_csv(csv_path, gamma_max=gmax, fit=fit)
            except FileFormatError as exc:
                raise FileFormatError(f"{where.path}: {key}.csv: {exc}") from None
        for k in ("gamma", "torque", "stiffness"):
            if k not in spec:
                if k == "stiffness":
                    continue
                raise where.error(key, f"missing key {k!r}: a measured spring needs csv = \"file.csv\" or "
                                  "arrays gamma and torque", got=False)
            arr = spec[k]
            if not isinstance(arr, list) or not all(
                    isinstance(v, (int, float)) and not isinstance(v, bool) for v in arr):
                raise where.error(f"{key}.{k}", "expected an array of numbers", arr)
        try:
            if fit is not None:
                return fit_spring(spec["gamma"], spec["torque"], stiffening=fit == "stiffening",
                                  gamma_max=gmax).law
            return MeasuredSpring(spec["gamma"], spec["torque"], gmax, source="",
                                  stiffness_data=spec.get("stiffness", ()))
        except VsmlabError as exc:
            raise FileFormatError(f"{where.path}: {key}: not a valid spring law: {exc}") from None
    try:
        return spring_from_spec(spec)
    except VsmlabError as exc:
        raise FileFormatError(f"{where.path}: {key}: {exc}") from None


def _resolve_spring(where, key, value, named, base_dir):
    """A law given by name (a key of ``named``, the ``[springs]`` table) or as an inline table."""
    if isinstance(value, str):
        if value not in named:
            defined = ", ".join(sorted(named)) or "none"
            raise where.error(key, f"expected the name of a law in [springs] (defined: {defined}) or an inline "
                              "table", value)
        return named[value]
    return _spring_from_table(where, key, value, base_dir)


def mechanism_from_dict(data: dict, *, source="<dict>", base_dir: str = ".") -> Mechanism:
    """Build a mechanism from the parsed content of a mechanism file (see the module docstring).

    Parameters
    ----------
    data : dict
        As returned by :func:`tomllib.load`.
    source : str, optional
        File name used in error messages.
    base_dir : str, optional
        Folder that relative CSV paths are resolved against.

    Returns
    -------
    Mechanism
        Named by ``data["name"]``, default the file name of ``source`` without its extension.

    Raises
    ------
    FileFormatError
        Naming the file, the key and what was expected; errors of the model (an invalid spring law, a
        bad geometry, too few actuated joints) are re-raised as this, with the file name.

    See Also
    --------
    load_mechanism : Reads the file first.

    Examples
    --------
    >>> import tomllib
    >>> from vsmlab.io import mechanism_from_dict
    >>> text = '''
    ... spring = {kind = "cubic", k1 = 2.0, k3 = 0.5}
    ... [[legs]]
    ... base = [-0.5, 0.0]
    ... r = 0.6
    ... l = 0.6
    ... base_joint = "via"
    ... elbow_joint = "passive"
    ... [[legs]]
    ... base = [0.5, 0.0]
    ... r = 0.6
    ... l = 0.6
    ... base_joint = "sea"
    ... elbow_joint = "passive"
    ... '''
    >>> mech = mechanism_from_dict(tomllib.loads(text), source="pair.toml")
    >>> mech.name, mech.symbol, mech.n_motors
    ('pair', 'R^2RR+R^RR', 3)
    """
    where = _Where(source)
    if not isinstance(data, dict):
        raise where.error("top level", "expected a table", data)
    unknown = sorted(set(data) - set(_TOP_KEYS))
    if unknown:
        raise where.error(f"key {unknown[0]!r}", f"unknown top-level key; allowed: {', '.join(_TOP_KEYS)}",
                          got=False)
    stem = os.path.splitext(os.path.basename(str(source)))[0]
    name = data.get("name", stem)
    if not isinstance(name, str) or not name.strip():
        raise where.error("name", "expected a non-empty string", name)
    if "description" in data and not isinstance(data["description"], str):
        raise where.error("description", "expected a string", data["description"])
    named = {}
    springs = data.get("springs", {})
    if not isinstance(springs, dict):
        raise where.error("springs", "expected a table of named spring laws ([springs.NAME])", springs)
    for sname, table in springs.items():
        named[sname] = _spring_from_table(where, f"springs.{sname}", table, base_dir)
    default = None
    if "spring" in data:
        default = _resolve_spring(where, "spring", data["spring"], named, base_dir)
    if "legs" not in data:
        raise where.error("legs", "missing key: expected at least 2 [[legs]] tables", got=False)
    legs_data = data["legs"]
    if not isinstance(legs_data, list) or not all(isinstance(t, dict) for t in legs_data):
        raise where.error("legs", "expected an array of [[legs]] tables", legs_data)
    if len(legs_data) < 2:
        raise where.error("legs", f"expected at least 2 [[legs]] tables, got {len(legs_data)}", got=False)
    legs = []
    for i, leg in enumerate(legs_data, start=1):
        at = f"[[legs]] #{i}"
        unknown = sorted(set(leg) - set(_LEG_KEYS))
        if unknown:
            raise where.error(f"{at}.{unknown[0]}", f"unknown key; allowed: {', '.join(_LEG_KEYS)}", got=False)
        for key in ("base", "r", "l", "base_joint", "elbow_joint"):
            if key not in leg:
                raise where.error(f"{at}.{key}", "missing key" + {
                    "base": ": expected the base position [x, y]", "r": ": expected the proximal link length",
                    "l": ": expected the distal link length",
                    "base_joint": ": expected one of passive, sea, via",
                    "elbow_joint": ": expected one of passive, sea, via"}[key], got=False)
        base = leg["base"]
        if not isinstance(base, list) or len(base) != 2:
            raise where.error(f"{at}.base", "expected an array of two numbers [x, y]", base)
        bx = _number(where, f"{at}.base[1]", base[0])
        by = _number(where, f"{at}.base[2]", base[1])
        r = _number(where, f"{at}.r", leg["r"], positive=True)
        l = _number(where, f"{at}.l", leg["l"], positive=True)
        joints = []
        for part in ("base", "elbow"):
            kind = leg[f"{part}_joint"]
            if not isinstance(kind, str) or kind.strip().lower() not in _JOINTS:
                raise where.error(f"{at}.{part}_joint", "unknown joint type: expected one of passive, sea, via",
                                  kind)
            kind = kind.strip().lower()
            skey = f"{part}_spring"
            if kind == "passive":
                if skey in leg:
                    raise where.error(f"{at}.{skey}", f"a passive joint has no spring: remove {skey} or make "
                                      f"{part}_joint sea or via", got=False)
                joints.append(Passive())
                continue
            if skey in leg:
                spring = _resolve_spring(where, f"{at}.{skey}", leg[skey], named, base_dir)
            elif default is not None:
                spring = default
            else:
                raise where.error(f"{at}.{skey}", f"missing key: the {kind} joint needs a spring law (a name "
                                  "from [springs] or an inline table), or give a top-level spring", got=False)
            joints.append(joint_from_name(kind, spring))
        try:
            legs.append(Leg((bx, by), r, l, joints[0], joints[1]))
        except VsmlabError as exc:
            raise FileFormatError(f"{where.path}: {at}: {exc}") from None
    platform = _platform_from_table(where, data["platform"], legs) if "platform" in data else None
    try:
        return Mechanism(tuple(legs), name.strip(), platform)
    except VsmlabError as exc:
        raise FileFormatError(f"{where.path}: {exc}") from None


def _platform_from_table(where, table, legs):
    """The :class:`~vsmlab.model.Platform` of a ``platform = {radius = a}`` or ``{points = [...]}`` table."""
    if not isinstance(table, dict):
        raise where.error("platform", "expected a table: platform = {radius = A} or {points = [[x, y], ...]}",
                          table)
    unknown = sorted(set(table) - set(_PLATFORM_KEYS))
    if unknown:
        raise where.error(f"platform.{unknown[0]}", f"unknown key; allowed: {', '.join(_PLATFORM_KEYS)}", got=False)
    if ("radius" in table) == ("points" in table):
        raise where.error("platform", "give either radius = A (points facing the bases) or points = [[x, y], ...] "
                          "(one per leg)", got=False)
    length = None
    if "characteristic_length" in table:
        length = _number(where, "platform.characteristic_length", table["characteristic_length"], positive=True)
    try:
        if "radius" in table:
            a = _number(where, "platform.radius", table["radius"], positive=True)
            return Platform.radial([leg.base for leg in legs], a, length)
        pts = table["points"]
        if not isinstance(pts, list) or len(pts) != len(legs):
            raise where.error("platform.points", f"expected an array of {len(legs)} points [x, y], one per leg", pts)
        out = []
        for k, pt in enumerate(pts, start=1):
            if not isinstance(pt, list) or len(pt) != 2:
                raise where.error(f"platform.points[{k}]", "expected two numbers [x, y]", pt)
            out.append((_number(where, f"platform.points[{k}][1]", pt[0]),
                        _number(where, f"platform.points[{k}][2]", pt[1])))
        return Platform(tuple(out), length)
    except FileFormatError:
        raise
    except VsmlabError as exc:
        raise FileFormatError(f"{where.path}: platform: {exc}") from None


def load_mechanism(path) -> Mechanism:
    """Read a mechanism file (TOML).

    Parameters
    ----------
    path : str or path-like
        See the module docstring for the format; CSV paths inside are relative to this file.

    Returns
    -------
    Mechanism
        Named by the file's ``name`` (default: the file name without ``.toml``).

    Raises
    ------
    FileFormatError
        If the file cannot be read, is not valid TOML (the message has tomllib's line and column), or a key
        is missing, of the wrong type or has a value outside what is allowed.

    See Also
    --------
    dump_mechanism : Writes a mechanism file.
    mechanism_from_dict : The same from parsed TOML.

    Examples
    --------
    Write a mechanism to a temporary folder and read it back:

    >>> import os, tempfile
    >>> import vsmlab
    >>> mech = vsmlab.design("3R^RR")
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     path = os.path.join(folder, "three_legs.toml")
    ...     vsmlab.dump_mechanism(mech, path, description="the paper's 3-leg design")
    ...     loaded = vsmlab.load_mechanism(path)
    >>> loaded == mech, loaded.name, loaded.p
    (True, '3R^RR', 3)
    """
    path = os.fspath(path)
    try:
        with open(path, "rb") as fh:
            data = tomllib.load(fh)
    except OSError as exc:
        raise FileFormatError(f"cannot read mechanism file {path!r}: {exc.strerror}") from None
    except tomllib.TOMLDecodeError as exc:
        raise FileFormatError(f"{path}: not valid TOML: {exc}") from None
    except UnicodeDecodeError as exc:
        raise FileFormatError(f"{path}: not valid TOML: not UTF-8 text ({exc.reason})") from None
    return mechanism_from_dict(data, source=path, base_dir=os.path.dirname(os.path.abspath(path)))


# --------------------------------------------------------------------------------------------------
# writing mechanism files
# --------------------------------------------------------------------------------------------------
def _toml_value(v) -> str:
    """A Python value (bool, number, str, list) as TOML text; numbers by ``repr``, so they read back exact."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float, np.floating, np.integer)):
        f = float(v)
        if not math.isfinite(f):
            raise FileFormatError(f"cannot write the non-finite number {f!r} to a mechanism file")
        return repr(f)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise FileFormatError(f"cannot write {v!r} ({type(v).__name__}) to a mechanism file")


def _spring_table(spring: SpringLaw, folder: str) -> list:
    """TOML lines (``key = value``) of one law.

    Parameters
    ----------
    spring : SpringLaw
        A built-in or measured law.
    folder : str
        Folder of the mechanism file, for the relative CSV path of a measured law.

    Returns
    -------
    list of str

    Raises
    ------
    FileFormatError
        For a :class:`~vsmlab.model.CallableSpring` or a law of an unknown kind.
    """
    if isinstance(spring, CallableSpring) or spring.kind not in SPRING_KINDS:
        raise FileFormatError(
            f"cannot write the spring {spring.describe()} to a mechanism file: only built-in laws "
            f"({', '.join(sorted(k for k in SPRING_KINDS if k != 'paper'))}) can be written")
    if isinstance(spring, MeasuredSpring):
        lines = ['kind = "measured"']
        if spring.source and os.path.isfile(spring.source):
            lines.append(f"csv = {_toml_value(os.path.relpath(os.path.abspath(spring.source), folder))}")
            if spring.fit:  # the file holds the measurements; the law is their fit
                lines.append(f"fit = {_toml_value(spring.fit)}")
        else:  # the samples themselves (a fit's exact values and slopes)
            lines.append(f"gamma = {_toml_value(spring.gamma_data)}")
            lines.append(f"torque = {_toml_value(spring.torque_data)}")
            if spring.stiffness_data:
                lines.append(f"stiffness = {_toml_value(spring.stiffness_data)}")
        lines.append(f"gamma_max = {_toml_value(spring.gamma_max)}")
        return lines
    params = spring.params()
    lines = [f"kind = {_toml_value(params.pop('kind'))}"]
    lines += [f"{k} = {_toml_value(v)}" for k, v in params.items()]
    return lines


def mechanism_to_toml(mech: Mechanism, folder: str = ".", description: str | None = None) -> str:
    """The text of a mechanism file for ``mech`` (see the module docstring).

    Every distinct law (compared by value) is written once in ``[springs]``, named ``paper`` for the paper's
    law, after the CSV file for a measured law, and after its kind otherwise (``cubic``, ``cubic2``, ...).

    Parameters
    ----------
    mech : Mechanism
        The mechanism to describe.
    folder : str, optional
        Folder the file will live in (CSV paths of measured laws are written relative to it).
    description : str, optional
        A one-line description stored in the file.

    Returns
    -------
    str
        TOML text that :func:`load_mechanism` reads back to an equal mechanism.

    Raises
    ------
    FileFormatError
        For a law that cannot be written (a :class:`~vsmlab.model.CallableSpring`), or a non-finite number.
    """
    laws = []  # distinct laws in order of first use, compared by value
    for c in mech.actuated:
        if c.joint.spring not in laws:
            laws.append(c.joint.spring)
    names = []
    for law in laws:
        if law == paper_spring():
            base = "paper"
        elif isinstance(law, MeasuredSpring) and law.source:
            base = os.path.splitext(os.path.basename(law.source))[0].replace(" ", "_")
        else:
            base = law.kind
        n, j = base, 1
        while n in names:
            j += 1
            n = f"{base}{j}"
        names.append(n)
    folder = os.path.abspath(folder)
    out = [f"# vsmlab mechanism file: {mech.symbol}", f"name = {_toml_value(mech.name)}"]
    if description:
        out.append(f"description = {_toml_value(description)}")
    if mech.platform is not None:
        out.append(f"platform = {_platform_text(mech)}")
    for law, n in zip(laws, names):
        out += ["", f"[springs.{n}]"] + _spring_table(law, folder)
    for leg in mech.legs:
        out += ["", "[[legs]]", f"base = {_toml_value(list(leg.base))}", f"r = {_toml_value(leg.r)}",
                f"l = {_toml_value(leg.l)}"]
        for part, joint in (("base", leg.base_joint), ("elbow", leg.elbow_joint)):
            out.append(f"{part}_joint = {_toml_value(joint.kind)}")
            if isinstance(joint, (SEA, VIA)):
                out.append(f"{part}_spring = {_toml_value(names[laws.index(joint.spring)])}")
    return "\n".join(out) + "\n"


def _platform_text(mech: Mechanism) -> str:
    """The inline table of a mechanism's platform: ``{radius = a}`` when its points face the bases, else points."""
    plat = mech.platform
    if plat.is_radial(mech.bases):
        parts = [f"radius = {_toml_value(plat.radius)}"]
    else:
        parts = [f"points = {_toml_value([list(p) for p in plat.attachments])}"]
    if plat.characteristic_length != plat.radius:
        parts.append(f"characteristic_length = {_toml_value(plat.characteristic_length)}")
    return "{" + ", ".join(parts) + "}"


def dump_mechanism(mech: Mechanism, path, *, description: str | None = None) -> None:
    """Write ``mech`` as a mechanism file (TOML), atomically; :func:`load_mechanism` reads it back equal.

    Parameters
    ----------
    mech : Mechanism
        Built-in laws are written with their parameters; measured laws as a CSV path relative to ``path``
        when they came from a CSV file that still exists, else as inline sample arrays.
    path : str or path-like
        The file to write (``.toml``); replaced if it exists.
    description : str, optional
        A one-line description stored in the file.

    Raises
    ------
    FileFormatError
        For a law that cannot be written (a :class:`~vsmlab.model.CallableSpring`).
    OptionError
        If the folder of ``path`` does not exist, ``path`` is a folder, or the file cannot be written.

    See Also
    --------
    load_mechanism : Reads it back (example there).
    mechanism_to_toml : The text without writing it.
    """

    path = os.fspath(path)
    text = mechanism_to_toml(mech, os.path.dirname(os.path.abspath(path)), description)
    with atomic_write(path) as fh:
        fh.write(text)
