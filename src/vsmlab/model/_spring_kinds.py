"""Spring laws by name, as written in mechanism files: ``{"kind": "cubic", "k1": 5, ...}`` to a law."""

from __future__ import annotations

from dataclasses import fields

from ..errors import SpringLawError
from ._closed_form_springs import CubicSpring, ExponentialSpring, LinearSpring, SineCubicSpring
from ._measured_spring import MeasuredSpring
from ._spring_law import SpringLaw

__all__ = ["SPRING_KINDS", "spring_from_spec"]

#: Built-in law kinds by name, as used in mechanism files and on the command line.
SPRING_KINDS = {
    "sine-cubic": SineCubicSpring,
    "paper": SineCubicSpring,
    "linear": LinearSpring,
    "cubic": CubicSpring,
    "exponential": ExponentialSpring,
    "measured": MeasuredSpring,
}


def spring_from_spec(spec: dict) -> SpringLaw:
    """Build a built-in law from a dict such as ``{"kind": "cubic", "k1": 5, "k3": 1, "gamma_max": 3}``.

    Parameters
    ----------
    spec : dict
        ``kind`` (one of :data:`SPRING_KINDS`, default ``"sine-cubic"``) and the law's parameters as numbers;
        parameters left out take the class defaults.  For ``kind = "measured"`` the keys of
        :meth:`MeasuredSpring.from_spec`.  Not modified.

    Returns
    -------
    SpringLaw

    Raises
    ------
    SpringLawError
        For an unknown kind, unknown or non-numeric parameters, or an invalid law.

    Examples
    --------
    >>> from vsmlab.model import spring_from_spec
    >>> spring_from_spec({"kind": "cubic", "k1": 2, "k3": 0.5}).describe()
    'cubic(k1=2, k3=0.5, gamma_max=3.14159)'
    >>> spring_from_spec({"kind": "paper"}) == spring_from_spec({})
    True
    """
    spec = dict(spec)
    kind = spec.pop("kind", "sine-cubic")
    if kind not in SPRING_KINDS:
        raise SpringLawError(
            f"unknown spring kind {kind!r}; allowed: {', '.join(sorted(SPRING_KINDS))}")
    cls = SPRING_KINDS[kind]
    if hasattr(cls, "from_spec"):  # laws with non-numeric parameters (MeasuredSpring)
        return cls.from_spec(spec)
    allowed = {f.name for f in fields(cls)}
    unknown = set(spec) - allowed
    if unknown:
        raise SpringLawError(
            f"spring kind {kind!r} has no parameter(s) {', '.join(sorted(unknown))}; "
            f"allowed: {', '.join(sorted(allowed))}")
    for key, value in spec.items():
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise SpringLawError(f"spring parameter {key}={value!r} must be a number")
    return cls(**{k: float(v) for k, v in spec.items()})
