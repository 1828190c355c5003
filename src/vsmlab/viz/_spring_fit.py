"""The figure of a spring law fitted to measurements: the data and the fit, its stiffness, the residuals.

Public functions
----------------
spring_fit_figure  torque against deflection (measurements and fitted law), the fit's stiffness, residuals
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from ..errors import InputError
from ..model import SpringFit

__all__ = ["spring_fit_figure"]


def spring_fit_figure(fit: SpringFit, *, title: str | None = None) -> Figure:
    """Three panels sharing the deflection axis: the measurements with the fitted torque, the fitted
    stiffness ``s'``, and the residuals ``torque - s(gamma)`` with their RMS band.

    Parameters
    ----------
    fit : SpringFit
        From :func:`vsmlab.model.fit_spring` or :func:`vsmlab.io.fit_spring_csv`.
    title : str, optional
        Default: the kind of fit, the source and the residuals.

    Returns
    -------
    Figure
        The three panels, one above the other.

    Raises
    ------
    InputError
        If ``fit`` is not a :class:`~vsmlab.model.SpringFit`.
    """
    if not isinstance(fit, SpringFit):
        raise InputError(f"spring_fit_figure needs a SpringFit (from fit_spring), got {type(fit).__name__}")
    law = fit.law
    g = np.asarray(fit.gamma, dtype=float)
    t = np.asarray(fit.torque, dtype=float)
    lo = -law.gamma_max if float(np.min(g)) < 0 else 0.0
    x = np.linspace(lo, law.gamma_max, 801)
    fig = Figure(figsize=(6.4, 7.0), layout="constrained")
    ax_t, ax_k, ax_r = fig.subplots(3, 1, sharex=True, height_ratios=(3, 1.6, 1.6))
    ax_t.plot(g, t, "o", ms=4, color="tab:blue", label=f"measurements ({g.size})", zorder=3)
    ax_t.plot(x, law.torque(x), "-", color="tab:red", lw=1.6,
              label=f"{fit.kind} fit ({fit.pieces} spline piece{'s' if fit.pieces != 1 else ''})")
    ax_t.set_ylabel("torque s(gamma)")
    ax_t.legend(loc="upper left", fontsize=9, frameon=True)
    ax_t.grid(alpha=0.3)
    k = law.stiffness(x)
    ax_k.plot(x, k, "-", color="tab:red", lw=1.4)
    ax_k.set_ylabel("stiffness s'(gamma)")
    ax_k.set_ylim(0.0, 1.08 * float(np.max(k)))
    ax_k.grid(alpha=0.3)
    stiff = "non-decreasing in |gamma|" if law.is_stiffening else "not monotone in |gamma|"
    ax_k.text(0.02, 0.92, f"fitted stiffness, {stiff}", transform=ax_k.transAxes, va="top", fontsize=8.5)
    r = np.asarray(fit.residuals, dtype=float)
    ax_r.axhspan(-fit.rms, fit.rms, color="0.88", zorder=0, label=f"RMS {fit.rms:.3g}")
    ax_r.axhline(0.0, color="0.4", lw=0.8)
    ax_r.plot(g, r, "o", ms=4, color="tab:blue", zorder=3, label=f"residuals (max |r| {fit.max_residual:.3g})")
    ax_r.set_ylabel("residual")
    ax_r.set_xlabel("deflection gamma (rad)")
    span = max(float(np.nanmax(np.abs(r))), fit.rms, 1e-300)
    ax_r.set_ylim(-1.3 * span, 2.1 * span)  # room for the legend above the points
    ax_r.legend(loc="upper left", fontsize=8.5, ncols=2, frameon=True)
    ax_r.grid(alpha=0.3)
    if title is None:
        import os
        src = f" of {os.path.basename(law.source)}" if law.source else ""
        title = f"{fit.kind.capitalize()} spring fit{src}"
    ax_t.set_title(title, fontsize=10)
    return fig
