"""Texts and small geometry shared by the titles of maps, schematics and the paper's figures.

Helpers of the modules of :mod:`vsmlab.viz` (not re-exported by its facade).
"""

from __future__ import annotations

import numpy as np

from ..model import DESIGNS, Mechanism

__all__ = ["base_circle", "geometry_label", "length_label", "latex_name", "display_name"]


def base_circle(mech: Mechanism):
    """Centre, shape (2,), and radius of the circle through the bases (mean distance from the centroid)."""
    c = mech.centroid
    return c, float(np.mean(np.linalg.norm(mech.bases - c, axis=1)))


def geometry_label(mech: Mechanism) -> str:
    """``r=0.5, l=0.25, e=0.5`` for a mechanism with equal legs on a circle, else its leg count."""
    c, e = base_circle(mech)
    equal = (np.ptp(mech.r) < 1e-12 and np.ptp(mech.l) < 1e-12
             and np.ptp(np.linalg.norm(mech.bases - c, axis=1)) < 1e-9)
    if equal:
        return f"r={mech.r[0]:g}, l={mech.l[0]:g}, e={e:g}"
    return f"{mech.n_legs} legs"


def length_label(name: str, mech: Mechanism | None = None) -> str:
    """An axis label of a length, with its unit: ``x (base-circle diameters)``.

    Lengths are dimensionless, in units of the diameter of the paper's base circle (``e = 0.5``).  For a
    mechanism whose bases lie on a circle of another radius, the label gives that circle's diameter instead,
    so it never claims a unit that does not hold; a diameter that prints as 1 (to the 3 digits shown) is the
    unit, so a mechanism file and a paper design with the same base circle get the same label.
    """
    if mech is not None:
        _, e = base_circle(mech)
        if f"{2 * e:.3g}" != "1":
            return f"{name} (dimensionless; base circle diameter {2 * e:.3g})"
    return f"{name} (base-circle diameters)"


def latex_name(mech_or_id) -> str:
    """The paper's notation of a design in mathtext, with the hat of a VIA on the R, not over its ``^2``.

    Mathtext sets ``\\hat{R}^2`` with the exponent raised above the hat, so at small sizes the hat reads as
    sitting on the 2; ``\\hat{R}{}^2`` sets the exponent as on a plain R.
    """
    name = mech_or_id.name if isinstance(mech_or_id, Mechanism) else str(mech_or_id)
    return DESIGNS[name].latex.replace(r"\hat{R}^2", r"\hat{R}{}^2")


def display_name(mech: Mechanism) -> str:
    """The mechanism's name, followed by the paper's notation for a paper design."""
    info = DESIGNS.get(mech.name)
    return f"{mech.name} ({latex_name(mech.name)})" if info is not None else mech.name
