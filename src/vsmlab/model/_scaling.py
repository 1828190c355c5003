"""Scaled copies of a mechanism: link lengths and base spread multiplied by factors."""

from __future__ import annotations

import math

import numpy as np

from ..errors import OptionError
from ._mechanism import Leg, Mechanism

__all__ = ["scaled_mechanism"]


def scaled_mechanism(mech: Mechanism, r: float = 1.0, l: float = 1.0, e: float = 1.0) -> Mechanism:
    """``mech`` with every leg's ``r`` and ``l`` multiplied by the factors ``r`` and ``l`` and the bases
    moved away from their centroid by the factor ``e``.

    Parameters
    ----------
    mech : Mechanism
    r, l, e : float
        Positive scale factors.

    Returns
    -------
    Mechanism
        A platform keeps its attachment points: ``e`` spreads the bases, not the platform.
    """
    for name, v in (("r", r), ("l", l), ("e", e)):
        if isinstance(v, bool) or not isinstance(v, (int, float, np.floating)) or not (math.isfinite(v) and v > 0):
            raise OptionError(f"scale factor {name}={v!r} must be a positive finite number")
    c = mech.centroid
    legs = tuple(Leg(tuple(c + e * (np.asarray(leg.base) - c)), leg.r * r, leg.l * l, leg.base_joint,
                     leg.elbow_joint) for leg in mech.legs)
    return Mechanism(legs, mech.name, mech.platform)
