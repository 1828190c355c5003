"""The design space of a task: the optimiser's parameters, and the mechanism of a point of it.

A candidate is ``params``, a dict of the optimiser's parameters: ``"design"`` (the paper design, when the
task chooses among several) and one value per variable.  :func:`candidate_mechanism` applies the task's fixed
values and then the variables to the candidate's mechanism file (a paper design is its own file, written by
:func:`vsmlab.io.mechanism_to_toml`) and builds it with :func:`vsmlab.io.mechanism_from_dict`, so a candidate
is exactly what its ``best.toml`` reads back as.
"""

from __future__ import annotations

import copy
import math

from ..io import mechanism_from_dict
from ..model import Mechanism, symmetric_bases
from ._task import Task

__all__ = ["DESIGN_PARAM", "candidate_mechanism", "candidate_label", "suggest", "centre_params"]

#: The optimiser's parameter that chooses among the task's paper designs.
DESIGN_PARAM = "design"


def suggest(trial, task: Task) -> dict:
    """Ask an Optuna trial for a candidate of the task's space.

    Parameters
    ----------
    trial : optuna.Trial
    task : Task

    Returns
    -------
    dict
        ``{"design": id}`` (when the task has more than one design) and ``{name: value}`` per variable.
    """
    params = {}
    if len(task.bases) > 1:
        params[DESIGN_PARAM] = trial.suggest_categorical(DESIGN_PARAM, [label for label, _ in task.bases])
    for v in task.variables:
        params[v.name] = trial.suggest_float(v.name, v.low, v.high)
    return params


def centre_params(task: Task, label: str | None = None) -> dict:
    """The candidate at the centre of every variable's interval (of one design), for estimates.

    Parameters
    ----------
    task : Task
    label : str, optional
        The design (default the first).

    Returns
    -------
    dict
    """
    params = {}
    if len(task.bases) > 1:
        params[DESIGN_PARAM] = label or task.bases[0][0]
    for v in task.variables:
        params[v.name] = 0.5 * (v.low + v.high)
    return params


def candidate_label(task: Task, params: dict) -> str:
    """The design (or mechanism file's name) of a candidate."""
    return params.get(DESIGN_PARAM, task.bases[0][0])


def candidate_mechanism(task: Task, params: dict) -> Mechanism:
    """The mechanism of a candidate: the task's fixed values, then its variables, applied to its base file.

    ``r`` and ``l`` set every leg's link lengths, ``legK.r`` and ``legK.l`` one leg's (after ``r`` and
    ``l``); ``e`` puts every base at that distance from the centroid of the file's bases (for a paper design,
    on its circle: the bases of :func:`~vsmlab.model.symmetric_bases`), ``legK.angle`` puts base K at that
    angle (degrees) about the same centroid; ``springs.NAME.PARAM`` sets a parameter of the named law;
    ``platform`` sets the platform radius (0: none).

    Parameters
    ----------
    task : Task
    params : dict

    Returns
    -------
    Mechanism

    Raises
    ------
    FileFormatError
        If the values make no valid mechanism (e.g. a spring parameter that makes the law decrease); an
        evaluation stores it as a failure with this reason.
    """
    label = candidate_label(task, params)
    base = dict(task.bases)[label]
    data = copy.deepcopy(base)
    values = dict(task.fixed)
    values.update({k: float(v) for k, v in params.items() if k != DESIGN_PARAM})
    legs = data["legs"]
    n = len(legs)
    for part in ("r", "l"):
        if part in values:
            for leg in legs:
                leg[part] = values[part]
        for k in range(1, n + 1):
            if f"leg{k}.{part}" in values:
                legs[k - 1][part] = values[f"leg{k}.{part}"]
    angles = {k: values[f"leg{k}.angle"] for k in range(1, n + 1) if f"leg{k}.angle" in values}
    if "e" in values or angles:
        _place_bases(task, base, legs, values.get("e"), angles)
    for key, value in values.items():
        if key.startswith("springs."):
            _, sname, param = key.split(".")
            data["springs"][sname][param] = value
    if "platform" in values:
        if values["platform"] > 0:
            data["platform"] = {"radius": values["platform"]}
        else:
            data.pop("platform", None)
    return mechanism_from_dict(data, source=f"candidate {label}", base_dir=task.base_dir)


def _place_bases(task, base, legs, e, angles):
    """Move the bases: distance ``e`` from the centroid of the base file's bases and angles (degrees)."""
    n = len(legs)
    if task.is_paper:
        # the paper's layout (SPEC section 1), bit for bit as vsmlab.design(id, e=e) places it
        radius = e if e is not None else math.hypot(*base["legs"][0]["base"])
        pts = symmetric_bases(n, radius)
        for k, leg in enumerate(legs, start=1):
            if k in angles:
                a = math.radians(angles[k])
                leg["base"] = [radius * math.cos(a), radius * math.sin(a)]
            else:
                leg["base"] = [float(pts[k - 1][0]), float(pts[k - 1][1])]
        return
    orig = [leg["base"] for leg in base["legs"]]
    cx = sum(b[0] for b in orig) / n
    cy = sum(b[1] for b in orig) / n
    for k, (leg, (bx, by)) in enumerate(zip(legs, orig), start=1):
        rho = math.hypot(bx - cx, by - cy) if e is None else e
        a = math.radians(angles[k]) if k in angles else math.atan2(by - cy, bx - cx)
        leg["base"] = [cx + rho * math.cos(a), cy + rho * math.sin(a)]
