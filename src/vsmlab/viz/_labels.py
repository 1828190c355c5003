"""Texts and small geometry shared by the titles of maps, schematics and the paper's figures (private)."""

from __future__ import annotations

import numpy as np

from .._shared import solution_text
from ..model import DESIGNS, Mechanism


def _base_circle(mech: Mechanism):
    """Centre, shape (2,), and radius of the circle through the bases (mean distance from the centroid)."""
    c = mech.centroid
    return c, float(np.mean(np.linalg.norm(mech.bases - c, axis=1)))


def _geometry_text(mech: Mechanism) -> str:
    """``r=0.5, l=0.25, e=0.5`` for a mechanism with equal legs on a circle, else its leg count."""
    c, e = _base_circle(mech)
    equal = (np.ptp(mech.r) < 1e-12 and np.ptp(mech.l) < 1e-12
             and np.ptp(np.linalg.norm(mech.bases - c, axis=1)) < 1e-9)
    if equal:
        return f"r={mech.r[0]:g}, l={mech.l[0]:g}, e={e:g}"
    return f"{mech.n_legs} legs"


def _solution_text(solution) -> str:
    """A kinematic solution, shape (n_legs,), as in figure titles: ``[1,2,1]``."""
    return solution_text(solution, "bracketed")


def _display_name(mech: Mechanism) -> str:
    """The mechanism's name, followed by the paper's notation for a paper design."""
    info = DESIGNS.get(mech.name)
    return f"{mech.name} ({info.latex})" if info is not None else mech.name
