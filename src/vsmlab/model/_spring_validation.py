"""Validation of spring laws: finite, odd, strictly increasing, ``stiffness = d torque / d gamma``.

The checks run on a uniform sample of ``[0, gamma_max]``; each names the first property that fails and where.
"""

from __future__ import annotations

import math
from dataclasses import fields

import numpy as np

from ..errors import SpringLawError

__all__ = ["validate_spring_law", "check_spring_parameters", "is_stiffening", "VALIDATION_SAMPLES"]

#: Number of deflection samples used to validate a law (and to tabulate it): 2048 intervals resolve
#: features of width ~1e-3 gamma_max, finer than any physical spring law has, at a cost of microseconds.
VALIDATION_SAMPLES = 2049
#: Relative tolerance of the oddness check ``|s(-g) + s(g)| <= tol * max|s|``: well above round-off of
#: closed-form laws (1e-16) and below any physically odd law's asymmetry worth reporting.
_ODD_RTOL = 1e-9
#: Relative tolerance of the check that ``stiffness`` is the derivative of ``torque``; a central difference
#: with step 1e-6 gamma_max is accurate to about 1e-10, so 1e-4 only catches real mistakes.
_DERIVATIVE_RTOL = 1e-4
#: Relative slack of the stiffening check (``s'`` non-decreasing in ``|gamma|``): flat stiffness (a linear law)
#: evaluated in floating point wobbles by ~1e-16 relative; 1e-10 accepts that and rejects any real decrease.
_STIFFENING_RTOL = 1e-10


def check_spring_parameters(law) -> None:
    """Check that every numeric dataclass field of ``law`` is finite and ``gamma_max`` is positive.

    Parameters
    ----------
    law : SpringLaw
        A dataclass instance.

    Raises
    ------
    SpringLawError
        Naming the first parameter that is not finite, or a non-positive ``gamma_max``.
    """
    for f in fields(law):
        value = getattr(law, f.name)
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            if not math.isfinite(value):
                raise SpringLawError(
                    f"{type(law).__name__}: parameter {f.name}={value!r} is not finite; "
                    "every spring parameter must be a finite number")
    if not (isinstance(law.gamma_max, (int, float)) and law.gamma_max > 0):
        raise SpringLawError(
            f"{type(law).__name__}: gamma_max={law.gamma_max!r} must be a positive finite number")


def validate_spring_law(law) -> None:
    """Check that the law is finite, odd, strictly increasing and that ``stiffness = d torque``.

    The checks run on :data:`VALIDATION_SAMPLES` uniform deflections of ``[0, gamma_max]``, in this order:
    output shapes; finite torque and stiffness on ``[-gamma_max, gamma_max]``; oddness
    ``|s(-g) + s(g)| <= 1e-9 max|s|``; ``s' > 0``; ``s`` strictly increasing; and ``stiffness`` within a
    relative 1e-4 of a central difference of ``torque``.

    Parameters
    ----------
    law : SpringLaw
        A law whose ``torque`` and ``stiffness`` take arrays of shape (m,) and return arrays of shape (m,).

    Raises
    ------
    SpringLawError
        Naming the first property that fails and where.

    See Also
    --------
    check_spring_parameters : The parameter checks that run before.
    """
    name = type(law).__name__
    gmax = float(law.gamma_max)
    g = np.linspace(0.0, gmax, VALIDATION_SAMPLES)
    with np.errstate(all="ignore"):
        s = np.asarray(law.torque(g), dtype=float)
        s_neg = np.asarray(law.torque(-g), dtype=float)
        k = np.asarray(law.stiffness(g), dtype=float)
    if s.shape != g.shape or k.shape != g.shape:
        raise SpringLawError(f"{name}: torque and stiffness must return arrays of the input's shape")
    bad = ~(np.isfinite(s) & np.isfinite(s_neg) & np.isfinite(k))
    if bad.any():
        raise SpringLawError(
            f"{name}: torque or stiffness is not finite at gamma={g[np.argmax(bad)]:.6g}; "
            f"the law must be finite on [-gamma_max, gamma_max] = [-{gmax:.6g}, {gmax:.6g}]")
    scale = max(float(np.max(np.abs(s))), 1e-300)
    odd_err = np.abs(s + s_neg)
    if np.max(odd_err) > _ODD_RTOL * scale:
        i = int(np.argmax(odd_err))
        raise SpringLawError(
            f"{name}: the law is not odd: s({g[i]:.6g}) = {s[i]:.6g} but s({-g[i]:.6g}) = {s_neg[i]:.6g}; "
            "a spring law must satisfy s(-gamma) = -s(gamma)")
    if np.any(k <= 0.0):
        i = int(np.argmax(k <= 0.0))
        raise SpringLawError(
            f"{name}: the stiffness s'(gamma) = {k[i]:.6g} at gamma={g[i]:.6g} is not positive; "
            "a spring law must be strictly increasing with s' > 0 on [0, gamma_max]")
    if np.any(np.diff(s) <= 0.0):
        i = int(np.argmax(np.diff(s) <= 0.0))
        raise SpringLawError(
            f"{name}: the law is not strictly increasing near gamma={g[i]:.6g}; "
            "a spring law must be strictly increasing on [0, gamma_max]")
    # stiffness must be the derivative of torque: compare with a central difference
    h = gmax * 1e-6
    gm = g[1:-1]
    with np.errstate(all="ignore"):
        fd = (np.asarray(law.torque(gm + h)) - np.asarray(law.torque(gm - h))) / (2 * h)
    kk = k[1:-1]
    rel = np.abs(fd - kk) / np.maximum(np.abs(kk), 1e-300)
    if rel.size and np.max(rel) > _DERIVATIVE_RTOL:
        i = int(np.argmax(rel))
        raise SpringLawError(
            f"{name}: stiffness({gm[i]:.6g}) = {kk[i]:.6g} is not the derivative of torque "
            f"(finite difference {fd[i]:.6g}); stiffness must be d torque / d gamma")


def is_stiffening(stiffness_samples) -> bool:
    """Whether sampled stiffnesses never decrease with the deflection.

    Parameters
    ----------
    stiffness_samples : ndarray, shape (m,)
        ``s'`` at ``0 <= gamma_1 < gamma_2 < ... < gamma_m``.

    Returns
    -------
    bool
        True if every step ``s'(gamma_{i+1}) - s'(gamma_i)`` is at least ``-1e-10 max|s'|``
        (:data:`_STIFFENING_RTOL`).
    """
    k = np.asarray(stiffness_samples, dtype=float)
    return bool(np.all(np.diff(k) >= -_STIFFENING_RTOL * np.max(np.abs(k))))
