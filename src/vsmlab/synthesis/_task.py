"""Synthesis task files (TOML): what a designer wants, read and checked before any work (SPEC section 13).

A task names the candidates (a choice among paper designs, or one mechanism file), the design variables
(``[low, high]``) and fixed values (a number), the region the end-effector must cover with its grid, the
load, the kinematic solution, and the objectives and constraints::

    name = "pick and place"
    [design]
    designs = ["3R^RR", "4R^RR", "2R^R^R"]      # or mechanism = "file.toml"
    [design.variables]
    r = [0.2, 0.6]
    l = [0.2, 0.6]
    e = 0.5
    [task]
    region = "workspace"
    resolution = 101
    load = [0, -5]
    solution = "best"
    min_condition = 1e-4
    [[objectives]]
    maximise = "wssm"
    [[constraints]]
    quantity = "area"
    min = 0.25

Every problem is an :class:`~vsmlab.errors.InputError` subclass whose one-line message names the file, the key,
what was wrong and what is allowed.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import re
import tomllib
from dataclasses import dataclass

from ..analysis import CONDITION_CUTOFF, check_resolution
from ..errors import FileFormatError, VsmlabError
from ..io import mechanism_from_dict, mechanism_to_toml
from ..model import DESIGN_IDS, SPRING_KINDS, design, design_info

__all__ = ["QUANTITIES", "POINT_QUANTITIES", "DESIGN_QUANTITIES", "DIRECTIONAL", "STATISTICS", "REGION_KINDS",
           "Variable", "Goal", "Region", "Task", "load_task", "task_from_dict", "task_from_text"]

#: Quantities of objectives and constraints (SPEC section 13), as written in task files.
QUANTITIES = ("wssm", "area", "coverage", "lndet-min", "lndet-max", "kdir-min", "kdir-max", "lambda-min-max",
              "lambda-max-min", "anisotropy-min", "link-length", "actuators")
#: Quantities defined at every point of the region, summarised over it by a statistic.
POINT_QUANTITIES = ("lndet-min", "lndet-max", "kdir-min", "kdir-max", "lambda-min-max", "lambda-max-min",
                    "anisotropy-min")
#: Quantities of the mechanism alone (no kinematic solution, no region).
DESIGN_QUANTITIES = ("link-length", "actuators")
#: Point quantities that take a ``direction`` (degrees) and run the directional branch and bound.
DIRECTIONAL = ("kdir-min", "kdir-max", "lambda-min-max", "lambda-max-min", "anisotropy-min")
#: How a point quantity is summarised over the region's points: their mean or their minimum.
STATISTICS = ("mean", "min")
#: Kinds of region: the workspace itself (the paper's grid), or a fixed shape.
REGION_KINDS = ("workspace", "disc", "rectangle", "polygon")

_TOP_KEYS = ("name", "description", "design", "task", "objectives", "constraints")
_DESIGN_KEYS = ("designs", "mechanism", "variables")
_TASK_KEYS = ("region", "resolution", "load", "solution", "min_condition")
_LEG_VARIABLE = re.compile(r"^leg([1-9][0-9]*)\.(r|l|angle)$")
_SPRING_VARIABLE = re.compile(r"^springs\.([^.]+)\.([^.]+)$")
_PAPER_SPRING = "paper"  # the name mechanism_to_toml gives the paper's law


def _kind(value) -> str:
    return {bool: "a boolean", int: "an integer", float: "a number", str: "a string", list: "an array",
            dict: "a table"}.get(type(value), type(value).__name__)


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


@dataclass(frozen=True)
class Variable:
    """One design variable: its name as in the task file and its bounds.

    Attributes
    ----------
    name : str
        ``r``, ``l``, ``e``, ``platform``, ``legK.r``, ``legK.l``, ``legK.angle`` (degrees) or
        ``springs.NAME.PARAM``.
    low, high : float
        ``low < high``.
    """

    name: str
    low: float
    high: float


@dataclass(frozen=True)
class Goal:
    """An objective or a constraint.

    Attributes
    ----------
    quantity : str
        One of :data:`QUANTITIES`.
    sense : str or None
        ``"maximise"`` or ``"minimise"`` for an objective, None for a constraint.
    statistic : str or None
        ``"mean"`` or ``"min"`` over the region for a point quantity (default ``"mean"``), else None.
    direction : float or None
        Degrees from the x axis for ``kdir-min`` and ``kdir-max``, else None.
    min, max : float or None
        A constraint's bounds (at least one).
    """

    quantity: str
    sense: str | None = None
    statistic: str | None = None
    direction: float | None = None
    min: float | None = None
    max: float | None = None

    @property
    def label(self) -> str:
        """The column name of the quantity, e.g. ``wssm``, ``mean lndet-max``, ``min kdir-max@30``."""
        text = self.quantity if self.statistic is None else f"{self.statistic} {self.quantity}"
        if self.direction is not None:
            text += f"@{self.direction:g}"
        return text

    @property
    def optuna_direction(self) -> str:
        """``"maximize"`` or ``"minimize"`` (an objective)."""
        return "maximize" if self.sense == "maximise" else "minimize"

    def violation(self, value: float) -> float:
        """How far ``value`` lies outside the constraint's bounds (0 inside, positive outside)."""
        out = 0.0
        if self.min is not None:
            out = max(out, self.min - value)
        if self.max is not None:
            out = max(out, value - self.max)
        return out


@dataclass(frozen=True)
class Region:
    """The region the end-effector must cover.

    Attributes
    ----------
    kind : str
        One of :data:`REGION_KINDS`.
    values : tuple
        ``()`` for the workspace, ``(x, y, radius)``, ``(x0, x1, y0, y1)`` or the polygon's vertices.
    """

    kind: str
    values: tuple = ()

    @property
    def text(self) -> str:
        """The region as written in a task file."""
        if self.kind == "workspace":
            return '"workspace"'
        vals = [list(v) for v in self.values] if self.kind == "polygon" else list(self.values)
        return "{" + f"{self.kind} = {json.dumps(vals)}" + "}"


@dataclass(frozen=True)
class Task:
    """A synthesis task, checked (see the module docstring and SPEC section 13).

    Attributes
    ----------
    name : str
    designs : tuple of str
        The paper design ids to choose among (empty for a mechanism file).
    bases : tuple of (str, dict)
        Each candidate's label and the parsed mechanism file it starts from (a paper design at geometry A, or
        the task's mechanism file), with ``base_dir`` for relative spring CSV paths.
    base_dir : str
    variables : tuple of Variable
    fixed : tuple of (str, float)
        Fixed values, applied before the variables.
    region : Region
    resolution : int
    load : tuple of float or None
    solution : str or tuple of int
        ``"best"`` or one solution (as given; checked against each candidate's legs).
    min_condition : float
    objectives : tuple of Goal
    constraints : tuple of Goal
    source : str
        The task file (for messages).
    """

    name: str
    designs: tuple
    bases: tuple
    base_dir: str
    variables: tuple
    fixed: tuple
    region: Region
    resolution: int
    load: tuple | None
    solution: object
    min_condition: float
    objectives: tuple
    constraints: tuple
    source: str = "<task>"

    @property
    def is_paper(self) -> bool:
        """The candidates are paper designs (not a mechanism file)."""
        return bool(self.designs)

    @property
    def directional(self) -> bool:
        """Some objective or constraint needs the directional branch and bound (slow today)."""
        return any(g.quantity in DIRECTIONAL for g in self.objectives + self.constraints)

    def fingerprint(self) -> str:
        """A hash of everything that decides the evaluations (not the name or file): a stored study is
        continued only by the same task."""
        data = {"bases": [[label, base] for label, base in self.bases], "variables": [list(map(str, (
            v.name, v.low, v.high))) for v in self.variables], "fixed": [list(map(str, f)) for f in self.fixed],
            "region": self.region.text, "resolution": self.resolution, "load": self.load,
            "solution": str(self.solution), "min_condition": self.min_condition,
            "objectives": [repr(g) for g in self.objectives], "constraints": [repr(g) for g in self.constraints]}
        return hashlib.sha256(json.dumps(data, sort_keys=True, default=str).encode()).hexdigest()[:16]


class _Where:
    def __init__(self, source):
        self.source = source

    def error(self, key, message, cls=FileFormatError):
        return cls(f"{self.source}: {key}: {message}")


def load_task(path) -> Task:
    """Read and check a synthesis task file (TOML; SPEC section 13).

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    Task

    Raises
    ------
    FileFormatError
        If the file cannot be read or is not valid TOML, or for a key or value outside what is allowed (an
        unknown variable, reversed bounds, an unknown objective, an empty region, ...): one line naming the file,
        the key, what was wrong and what is allowed.
    UnknownDesignError
        For an unknown design id (with "did you mean").
    """
    path = os.fspath(path)
    try:
        with open(path, "rb") as fh:
            text = fh.read().decode("utf-8")
    except OSError as exc:
        raise FileFormatError(f"cannot read task file {path!r}: {exc.strerror}") from None
    except UnicodeDecodeError as exc:
        raise FileFormatError(f"{path}: not valid TOML: not UTF-8 text ({exc.reason})") from None
    return task_from_text(text, source=path, base_dir=os.path.dirname(os.path.abspath(path)))


def task_from_text(text: str, *, source: str = "<task>", base_dir: str = ".") -> Task:
    """:func:`task_from_dict` of TOML text (``load_task`` without the file).

    Parameters
    ----------
    text : str
    source : str, optional
        Name in messages.
    base_dir : str, optional
        Folder that ``mechanism = "file.toml"`` is relative to.

    Returns
    -------
    Task
    """
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise FileFormatError(f"{source}: not valid TOML: {exc}") from None
    return task_from_dict(data, source=source, base_dir=base_dir)


def task_from_dict(data: dict, *, source: str = "<task>", base_dir: str = ".") -> Task:
    """Check the parsed content of a task file and build the :class:`Task`.

    Parameters
    ----------
    data : dict
        As :func:`tomllib.loads` returns it.
    source : str, optional
    base_dir : str, optional

    Returns
    -------
    Task

    Raises
    ------
    FileFormatError, UnknownDesignError
        See :func:`load_task`.

    Examples
    --------
    >>> from vsmlab.synthesis import task_from_text
    >>> task = task_from_text('''
    ... [design]
    ... designs = ["3R^RR"]
    ... variables = {r = [0.3, 0.5], l = 0.4}
    ... [task]
    ... resolution = 21
    ... [[objectives]]
    ... maximise = "wssm"
    ... ''')
    >>> task.variables, task.fixed, task.objectives[0].label
    ((Variable(name='r', low=0.3, high=0.5),), (('l', 0.4),), 'wssm')
    """
    w = _Where(source)
    if not isinstance(data, dict):
        raise w.error("top level", "expected a table")
    unknown = sorted(set(data) - set(_TOP_KEYS))
    if unknown:
        raise w.error(repr(unknown[0]), f"unknown top-level key; allowed: {', '.join(_TOP_KEYS)}")
    name = data.get("name", os.path.splitext(os.path.basename(str(source)))[0] or "task")
    if not isinstance(name, str) or not name.strip():
        raise w.error("name", f"expected a non-empty string, got {name!r}")
    dsec = _table(w, data, "design", required=True)
    unknown = sorted(set(dsec) - set(_DESIGN_KEYS))
    if unknown:
        raise w.error(f"design.{unknown[0]}", f"unknown key; allowed: {', '.join(_DESIGN_KEYS)}")
    designs, bases, file_dir = _candidates(w, dsec, base_dir)
    tsec = _table(w, data, "task", required=False)
    unknown = sorted(set(tsec) - set(_TASK_KEYS))
    if unknown:
        raise w.error(f"task.{unknown[0]}", f"unknown key; allowed: {', '.join(_TASK_KEYS)}")
    try:
        resolution = check_resolution(tsec.get("resolution", 101))
    except VsmlabError as exc:
        raise w.error("task.resolution", str(exc)) from None
    region = _region(w, tsec.get("region", "workspace"), resolution)
    load = _load(w, tsec.get("load"))
    solution = _solution(w, tsec.get("solution", "best"), bases)
    mc = tsec.get("min_condition", CONDITION_CUTOFF)
    if not _is_number(mc) or not 0 <= mc < 1:
        raise w.error("task.min_condition", f"expected a number in [0, 1) (the condition index cut-off, default "
                      f"{CONDITION_CUTOFF:g}), got {mc!r}")
    dof = 3 if any(b.get("platform") for _, b in bases) else 2
    variables, fixed = _variables(w, dsec.get("variables", {}), bases, bool(designs))
    if any(v.name == "platform" for v in variables) or any(n == "platform" and val > 0 for n, val in fixed):
        dof = 3
    if load is not None and len(load) != dof:
        if not (dof == 3 and len(load) == 2):
            raise w.error("task.load", f"expected [fx, fy] (or [fx, fy, mz] on a platform), got {list(load)}")
    objectives = _goals(w, data.get("objectives"), "objectives", dof)
    if not objectives:
        raise w.error("objectives", "at least one [[objectives]] table is needed, e.g. maximise = \"wssm\"")
    constraints = _goals(w, data.get("constraints", []), "constraints", dof)
    return Task(name.strip(), designs, bases, file_dir, variables, fixed, region, resolution, load, solution,
                float(mc), objectives, constraints, str(source))


def _table(w, data, key, *, required):
    if key not in data:
        if required:
            raise w.error(f"[{key}]", "missing table")
        return {}
    if not isinstance(data[key], dict):
        raise w.error(key, f"expected a table, got {_kind(data[key])}")
    return data[key]


def _candidates(w, dsec, base_dir):
    has_designs, has_file = "designs" in dsec, "mechanism" in dsec
    if has_designs == has_file:
        raise w.error("design", "give either designs = [\"3R^RR\", ...] (paper designs to choose among) or "
                      "mechanism = \"file.toml\" (one mechanism file)")
    if has_designs:
        ids = dsec["designs"]
        if isinstance(ids, str):
            ids = [ids]
        if not isinstance(ids, list) or not ids or not all(isinstance(d, str) for d in ids):
            raise w.error("design.designs", f"expected a non-empty array of design ids ({', '.join(DESIGN_IDS)})")
        try:
            ids = tuple(dict.fromkeys(design_info(d).id for d in ids))
        except VsmlabError as exc:
            raise type(exc)(f"{w.source}: design.designs: {exc}") from None
        bases = tuple((d, tomllib.loads(mechanism_to_toml(design(d)))) for d in ids)
        return ids, bases, os.path.abspath(base_dir)
    rel = dsec["mechanism"]
    if not isinstance(rel, str) or not rel:
        raise w.error("design.mechanism", f"expected the path of a mechanism file, got {rel!r}")
    path = os.path.normpath(os.path.join(base_dir, rel))
    try:
        with open(path, "rb") as fh:
            mdata = tomllib.load(fh)
    except OSError as exc:
        raise w.error("design.mechanism", f"cannot read {path!r}: {exc.strerror}") from None
    except tomllib.TOMLDecodeError as exc:
        raise w.error("design.mechanism", f"{path}: not valid TOML: {exc}") from None
    fdir = os.path.dirname(os.path.abspath(path))
    mech = mechanism_from_dict(mdata, source=path, base_dir=fdir)  # a bad file fails here, with its name
    mdata.setdefault("name", mech.name)
    return (), ((mech.name, mdata),), fdir


def _region(w, value, resolution):
    if isinstance(value, str):
        if value != "workspace":
            raise w.error("task.region", f"expected \"workspace\" or a table {{disc = [x, y, radius]}}, "
                          f"{{rectangle = [x0, x1, y0, y1]}} or {{polygon = [[x, y], ...]}}, got {value!r}")
        return Region("workspace")
    if not isinstance(value, dict) or len(value) != 1:
        raise w.error("task.region", "expected \"workspace\" or one of {disc = [x, y, radius]}, "
                      "{rectangle = [x0, x1, y0, y1]}, {polygon = [[x, y], ...]}")
    (kind, vals), = value.items()
    if kind not in REGION_KINDS[1:]:
        raise w.error("task.region", f"unknown region {kind!r}; allowed: workspace, disc, rectangle, polygon")
    key = f"task.region.{kind}"
    if kind == "disc":
        if not (isinstance(vals, list) and len(vals) == 3 and all(map(_is_number, vals))):
            raise w.error(key, f"expected [x, y, radius], got {vals!r}")
        if vals[2] <= 0:
            raise w.error(key, f"the region is empty: the radius {vals[2]!r} must be positive")
        region = Region("disc", tuple(float(v) for v in vals))
    elif kind == "rectangle":
        if not (isinstance(vals, list) and len(vals) == 4 and all(map(_is_number, vals))):
            raise w.error(key, f"expected [x0, x1, y0, y1], got {vals!r}")
        if not (vals[0] < vals[1] and vals[2] < vals[3]):
            raise w.error(key, f"the region is empty: expected x0 < x1 and y0 < y1, got {vals!r}")
        region = Region("rectangle", tuple(float(v) for v in vals))
    else:
        if not (isinstance(vals, list) and len(vals) >= 3 and all(
                isinstance(p, list) and len(p) == 2 and all(map(_is_number, p)) for p in vals)):
            raise w.error(key, f"expected at least 3 vertices [[x, y], ...], got {vals!r}")
        pts = [(float(x), float(y)) for x, y in vals]
        twice_area = sum(x0 * y1 - x1 * y0 for (x0, y0), (x1, y1) in zip(pts, pts[1:] + pts[:1]))
        if abs(twice_area) < 1e-12:
            raise w.error(key, "the region is empty: the polygon's vertices enclose no area")
        region = Region("polygon", tuple(pts))
    from ._evaluate import region_grid
    if region_grid(region, resolution)[0].shape[0] == 0:
        raise w.error(key, f"the region is empty: no point of its {resolution} x {resolution} grid lies inside "
                      "it (raise task.resolution or enlarge the region)")
    return region


def _load(w, value):
    if value is None:
        return None
    if not (isinstance(value, list) and len(value) in (2, 3) and all(map(_is_number, value))):
        raise w.error("task.load", f"expected [fx, fy] (or [fx, fy, mz] on a platform), got {value!r}")
    return tuple(float(v) for v in value)


def _solution(w, value, bases):
    if value == "best":
        return "best"
    from ..model import parse_solution
    n_legs = {len(b["legs"]) for _, b in bases}
    if len(n_legs) > 1:
        raise w.error("task.solution", "the designs have different numbers of legs: give solution = \"best\"")
    try:
        return parse_solution(value, n_legs.pop())
    except VsmlabError as exc:
        raise w.error("task.solution", f"expected \"best\" or one kinematic solution: {exc}") from None


def _variable_names_allowed(bases, paper):
    legs = min(len(b["legs"]) for _, b in bases)
    springs = sorted({n for _, b in bases for n in b.get("springs", {})})
    text = (f"r, l, e, platform, leg1.r ... leg{legs}.r, leg1.l ..., leg1.angle ... (degrees)"
            + (f", springs.NAME.PARAM with NAME one of {', '.join(springs)}" if springs else ""))
    return text


def _variables(w, table, bases, paper):
    if not isinstance(table, dict):
        raise w.error("design.variables", f"expected a table of variables, got {_kind(table)}")
    variables, fixed = [], []
    n_legs = min(len(b["legs"]) for _, b in bases)
    for name, value in table.items():
        key = f"design.variables.{name}"
        _check_variable_name(w, key, name, bases, n_legs)
        positive = name in ("r", "l", "e") or name.endswith((".r", ".l"))
        nonneg = name == "platform"
        if _is_number(value):
            v = float(value)
            if (positive and v <= 0) or (nonneg and v < 0):
                raise w.error(key, f"expected a {'positive' if positive else 'non-negative'} number, got {value!r}")
            fixed.append((name, v))
            continue
        if not (isinstance(value, list) and len(value) == 2 and all(map(_is_number, value))):
            raise w.error(key, f"expected a number (fixed) or [low, high] (a variable), got {value!r}")
        low, high = float(value[0]), float(value[1])
        if low > high:
            raise w.error(key, f"the bounds are reversed: got [{value[0]!r}, {value[1]!r}], expected [low, high] "
                          "with low < high")
        if low == high:
            raise w.error(key, f"low = high = {low:g}: give a number to fix it, or [low, high] with low < high")
        if (positive and low <= 0) or (nonneg and low < 0):
            raise w.error(key, f"expected {'positive' if positive else 'non-negative'} bounds, got {value!r}")
        variables.append(Variable(name, low, high))
    return tuple(variables), tuple(fixed)


def _check_variable_name(w, key, name, bases, n_legs):
    allowed = _variable_names_allowed(bases, True)
    if name in ("r", "l", "e", "platform"):
        if name == "platform":
            short = [label for label, b in bases if sum(
                leg.get(f"{p}_joint", "passive") != "passive" for leg in b["legs"] for p in ("base", "elbow")) < 3]
            if short:
                raise w.error(key, f"{', '.join(short)} cannot hold a platform (fewer than 3 actuated joints); "
                              "remove the platform variable or those designs")
        return
    m = _LEG_VARIABLE.match(name)
    if m:
        k = int(m.group(1))
        if k > n_legs:
            raise w.error(key, f"unknown variable: leg {k} does not exist (the candidates have {n_legs} legs or "
                          f"more); allowed: {allowed}")
        return
    m = _SPRING_VARIABLE.match(name)
    if m:
        sname, param = m.groups()
        for label, b in bases:
            springs = b.get("springs", {})
            if sname not in springs:
                raise w.error(key, f"unknown variable: {label} has no spring law named {sname!r} (its laws: "
                              f"{', '.join(sorted(springs)) or 'none'})")
            kind = springs[sname].get("kind", "sine-cubic")
            cls = SPRING_KINDS.get(kind)
            from dataclasses import fields
            params = sorted(f.name for f in fields(cls)) if cls is not None and kind != "measured" else []
            if param not in params:
                raise w.error(key, f"unknown variable: the {kind} law {sname!r} has no parameter {param!r}; "
                              f"allowed: {', '.join(params) or 'none (a measured law has no parameters)'}")
        return
    raise w.error(key, f"unknown variable {name!r}; allowed: {allowed}")


def _goals(w, items, what, dof):
    if items is None:
        return ()
    if isinstance(items, dict):
        items = [items]
    if not isinstance(items, list) or not all(isinstance(t, dict) for t in items):
        raise w.error(what, f"expected [[{what}]] tables")
    out = []
    for i, t in enumerate(items, start=1):
        key = f"[[{what}]] #{i}"
        if what == "objectives":
            senses = [s for s in ("maximise", "minimise") if s in t]
            if len(senses) != 1:
                raise w.error(key, "expected exactly one of maximise = \"QUANTITY\" or minimise = \"QUANTITY\"")
            sense = senses[0]
            quantity = t[sense]
            allowed_keys = {sense, "statistic", "direction"}
        else:
            sense = None
            if "quantity" not in t:
                raise w.error(key, "missing key 'quantity'")
            quantity = t["quantity"]
            allowed_keys = {"quantity", "statistic", "direction", "min", "max"}
        unknown = sorted(set(t) - allowed_keys)
        if unknown:
            raise w.error(f"{key}.{unknown[0]}", f"unknown key; allowed: {', '.join(sorted(allowed_keys))}")
        if not isinstance(quantity, str) or quantity not in QUANTITIES:
            raise w.error(key, f"unknown {'objective' if sense else 'quantity'} {quantity!r}; allowed: "
                          f"{', '.join(QUANTITIES)}")
        statistic = t.get("statistic")
        if quantity in POINT_QUANTITIES:
            statistic = "mean" if statistic is None else statistic
            if statistic not in STATISTICS:
                raise w.error(f"{key}.statistic", f"expected one of {', '.join(STATISTICS)} (over the region's "
                              f"points), got {statistic!r}")
        elif statistic is not None:
            raise w.error(f"{key}.statistic", f"{quantity} is one number per design: it takes no statistic "
                          f"(only {', '.join(POINT_QUANTITIES)} do)")
        direction = t.get("direction")
        if quantity in ("kdir-min", "kdir-max"):
            if not _is_number(direction):
                raise w.error(f"{key}.direction", f"{quantity} needs direction = DEGREES (a finite number), got "
                              f"{direction!r}")
            direction = float(direction)
        elif direction is not None:
            raise w.error(f"{key}.direction", f"only kdir-min and kdir-max take a direction, not {quantity}")
        if quantity in DIRECTIONAL and dof == 3:
            raise w.error(key, f"{quantity} is not a synthesis objective on a platform: a platform's eigenvalues are "
                               "those of K' = D K_X D with the characteristic length, which follows the platform "
                               "radius, so they would not compare across candidates, and its search is uncompiled "
                               "(milliseconds to seconds per pose; SPEC section 12); vsmlab map and vsmlab point "
                               "compute them")
        lo = hi = None
        if sense is None:
            lo, hi = t.get("min"), t.get("max")
            if lo is None and hi is None:
                raise w.error(key, "a constraint needs min = V, max = V or both")
            for k, v in (("min", lo), ("max", hi)):
                if v is not None and not _is_number(v):
                    raise w.error(f"{key}.{k}", f"expected a finite number, got {v!r}")
            if lo is not None and hi is not None and lo > hi:
                raise w.error(key, f"the bounds are reversed: min = {lo!r} > max = {hi!r}")
            lo = None if lo is None else float(lo)
            hi = None if hi is None else float(hi)
        out.append(Goal(quantity, sense, statistic, direction, lo, hi))
    labels = [g.label for g in out]
    if what == "objectives" and len(set(labels)) != len(labels):
        raise w.error(what, f"an objective is given twice: {', '.join(labels)}")
    return tuple(out)

