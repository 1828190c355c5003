"""How each map quantity is computed: the registry's names bound to the analysis functions.

A quantity's plain facts (name, colour-bar label, unit, menu text, whether it needs a direction, whether it is
2-DOF only) are declared once, in :data:`vsmlab._constants.QUANTITY_REGISTRY`, where the command line's parser
reads them without NumPy.  This module adds, for each quantity :func:`~vsmlab.analysis.map_quantity` computes,
which function computes it and which part of that function's result is the map; ``map_quantity`` reads
nothing else.  (The platform's ``orientation-range`` has its own grid of orientations:
:func:`~vsmlab.analysis.orientation_map` computes it, not ``map_quantity``.)

Public names
------------
QuantityBinding    one quantity's computation: the function, its quantity argument, the values read
QUANTITY_BINDINGS  the binding of every quantity of ``map_quantity``, by name, in the registry's order
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from .._constants import QUANTITY_REGISTRY, MapQuantity

__all__ = ["QuantityBinding", "QUANTITY_BINDINGS"]


@dataclass(frozen=True)
class QuantityBinding:
    """How one map quantity is computed over a workspace.

    Attributes
    ----------
    quantity : MapQuantity
        Its plain facts, from :data:`~vsmlab._constants.QUANTITY_REGISTRY`.
    function : callable
        The analysis function that computes it: :func:`~vsmlab.analysis.stiffness_range` (the certified range
        of ``ln det K_x``) or :func:`~vsmlab.analysis.directional_range` (each imported on its first call).
    argument : str or None
        The quantity argument of ``directional_range`` (``"kdir"``, ``"lambda-min"``, ...); None for
        ``stiffness_range``.
    values : callable
        ``values(ws, rng) -> ndarray, shape (M,)``: the map at the ``M`` points of the workspace ``ws`` from
        the result ``rng`` of ``function`` there.
    """

    quantity: MapQuantity
    function: Callable
    argument: str | None
    values: Callable

    def compute(self, ws, *, space: str = "consistent", load=None, geometric: bool = False, direction=None,
                progress=None, workers: int = 1):
        """The quantity over a workspace, and the range it was read from.

        Parameters
        ----------
        ws : Workspace
            With ``M`` points.
        space : {"consistent", "paper"}, optional
        load : array-like, shape (m,), optional
        geometric : bool, optional
        direction : float, optional
            Degrees from the x axis (a quantity that needs one; checked by the caller).
        progress : callable, optional
            ``progress(done, total, what)``, passed on to ``function`` (``"extremes"`` of
            ``stiffness_range``, ``"directional poses"`` of ``directional_range``).
        workers : int, optional
            The worker processes of ``function`` (default 1): forked where it shares its poses (the certified
            branch and bound, with enough work), the same result for any count.

        Returns
        -------
        values : ndarray, shape (M,)
        rng : StiffnessRange or DirectionalRange
        """
        if self.argument is None:
            rng = self.function(ws.config, space=space, load=load, geometric=geometric, progress=progress,
                                workers=workers)
        else:
            rng = self.function(ws.config, self.argument, direction=direction, space=space, load=load,
                                geometric=geometric, progress=progress, workers=workers)
        return self.values(ws, rng), rng


def _certified(name: str) -> Callable:
    """``vsmlab.analysis.certified.<name>``, imported when first called: the registry is read (by the
    command line, the explorer) without importing the optimiser and its compiled kernels."""

    def call(*args, **kwargs):
        from . import certified
        return getattr(certified, name)(*args, **kwargs)

    call.__name__ = call.__qualname__ = name
    call.__doc__ = f":func:`vsmlab.analysis.certified.{name}`, imported on its first call."
    return call


stiffness_range = _certified("stiffness_range")
directional_range = _certified("directional_range")


def _span(ws, rng) -> np.ndarray:
    """``max - min`` over the preload of a :class:`~vsmlab.analysis.DirectionalRange`."""
    return rng.maximum.value - rng.minimum.value


def _as_floats(read):
    """``values(ws, rng)`` that reads ``read(ws, rng)`` as a float array."""
    return lambda ws, rng: np.array(read(ws, rng), dtype=float)


#: The binding of every quantity :func:`~vsmlab.analysis.map_quantity` computes (``stiffness`` and ``control``
#: groups of the registry), by name.
QUANTITY_BINDINGS = {b.quantity.name: b for b in (
    QuantityBinding(QUANTITY_REGISTRY["lndet-min"], stiffness_range, None, _as_floats(lambda ws, r: r.minimum.lndet)),
    QuantityBinding(QUANTITY_REGISTRY["lndet-max"], stiffness_range, None, _as_floats(lambda ws, r: r.maximum.lndet)),
    QuantityBinding(QUANTITY_REGISTRY["sv"], stiffness_range, None, _as_floats(lambda ws, r: r.sv)),
    # the stiffness range too, though the condition index does not need it: a map draws its ellipses
    QuantityBinding(QUANTITY_REGISTRY["condition"], stiffness_range, None,
                    _as_floats(lambda ws, r: ws.config.condition)),
    QuantityBinding(QUANTITY_REGISTRY["kdir-range"], directional_range, "kdir", _span),
    QuantityBinding(QUANTITY_REGISTRY["lambda-min-range"], directional_range, "lambda-min", _span),
    QuantityBinding(QUANTITY_REGISTRY["lambda-max-range"], directional_range, "lambda-max", _span),
    QuantityBinding(QUANTITY_REGISTRY["anisotropy-range"], directional_range, "anisotropy", _span),
)}
