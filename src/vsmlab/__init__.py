"""Stiffness analysis and design of planar variable stiffness mechanisms (vsmlab).

The model is that of Stoeffler, Kumar and Müller, *A Comparative Study on 2-DOF Variable Stiffness
Mechanisms* (``docs/SPEC.md`` in the source tree says how vsmlab reads it).  The main entry points, from what
a mechanism is to what it can do:

- :func:`design` (the paper's six designs) or :class:`Mechanism` / :class:`Leg` with :class:`SEA`,
  :class:`VIA` and :class:`Passive` joints (your own), or :func:`load_mechanism` (a TOML file, written by
  :func:`dump_mechanism`);
- spring laws: :func:`paper_spring` (``5 sin(gamma) + gamma^3``), :class:`SineCubicSpring`,
  :class:`LinearSpring`, :class:`CubicSpring`, :class:`ExponentialSpring`, :class:`MeasuredSpring`,
  :func:`fit_spring` (a monotone or stiffening law fitted to noisy measurements);
- :func:`configure`: inverse kinematics and Jacobians ``A = d q_a / d x`` at a batch of poses;
- :func:`workspace`: the grid points that every leg reaches and that pass the condition filter;
- :func:`cartesian_stiffness`: ``K_x = A^T K_q A`` (plus the optional geometric term);
- :func:`stiffness_range`: the minimum and maximum ``ln det K_x`` the preload can reach at each pose;
- :func:`directional_range`: the certified range of ``k_d = d^T K_x d``, the principal stiffnesses and the
  anisotropy over the preload; :func:`preload_for`: the preload that gives a wanted stiffness;
- :func:`wssm`, :func:`stiffness_table`: the paper's stiffness variation metric and its Table 1;
- :func:`sweep`: ``wssm`` and workspace area over grids of geometries, on Dask;
- :func:`synthesize`: a mechanism optimised for a task file (design, lengths, bases, springs), on Dask.

Subpackages: :mod:`vsmlab.model` (what a mechanism is), :mod:`vsmlab.analysis` (what it does),
:mod:`vsmlab.io` (files), :mod:`vsmlab.viz` (figures, Matplotlib), :mod:`vsmlab.sweeps`,
:mod:`vsmlab.report`, :mod:`vsmlab.explore` (the interactive explorer, ``vsmlab explore``) and
:mod:`vsmlab.cli`.  Every error vsmlab raises on bad input derives from
:class:`VsmlabError` (:mod:`vsmlab.errors`).

Examples
--------
>>> import vsmlab
>>> res = vsmlab.wssm(vsmlab.design("2R^2RR"), (1, 1), resolution=21)
>>> round(res.wssm, 4), res.points
(3.1873, 22)
"""

import importlib as _importlib

from .errors import VsmlabError  # dependency-free, like vsmlab._constants

#: Where each public name lives: imported on first use (PEP 562), so that ``import vsmlab`` (and the command
#: line's ``--help`` and ``--version``) does not import NumPy, SciPy or Dask before they are needed.
_EXPORTS = {
    **dict.fromkeys(["Configuration", "StiffnessExtreme", "StiffnessRange", "StiffnessTable", "Workspace",
                     "WssmResult", "cartesian_stiffness", "configure", "stiffness_range", "stiffness_table",
                     "workspace", "wssm", "preload_for", "PreloadResult", "directional_range"], "vsmlab.analysis"),
    **dict.fromkeys(["dump_mechanism", "load_mechanism"], "vsmlab.io"),
    **dict.fromkeys(["DESIGN_IDS", "PAPER_GEOMETRIES"], "vsmlab._constants"),
    **dict.fromkeys(["SEA", "VIA", "CubicSpring", "ExponentialSpring", "Leg", "LinearSpring", "MeasuredSpring",
                     "Mechanism", "Passive", "SineCubicSpring", "SpringLaw", "design", "paper_spring", "solutions",
                     "symmetric_bases", "fit_spring", "SpringFit"], "vsmlab.model"),
    "sweep": "vsmlab.sweeps",
    "synthesize": "vsmlab.synthesis",
}
#: Subpackages reachable as attributes (``vsmlab.analysis``) without importing them first.
_SUBPACKAGES = ("model", "analysis", "io", "viz", "sweeps", "report", "explore", "cli", "errors", "synthesis")

__all__ = [
    "DESIGN_IDS", "PAPER_GEOMETRIES", "design", "VsmlabError", "dump_mechanism", "load_mechanism", "SEA", "VIA",
    "Passive", "Configuration", "configure", "Leg", "Mechanism", "solutions", "symmetric_bases", "StiffnessTable",
    "WssmResult", "stiffness_table", "wssm", "StiffnessExtreme", "StiffnessRange", "stiffness_range",
    "CubicSpring", "ExponentialSpring", "LinearSpring", "MeasuredSpring", "SineCubicSpring", "SpringLaw",
    "paper_spring", "cartesian_stiffness", "sweep", "Workspace", "workspace", "__version__", "preload_for",
    "PreloadResult", "directional_range", "fit_spring", "SpringFit", "synthesize",
]


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version
    try:
        return version("vsmlab")
    except PackageNotFoundError:  # running from a source tree without installation
        return "0.0.0+unknown"


def __getattr__(name: str):
    """Import a public name (or a subpackage) on first use and keep it (PEP 562)."""
    if name == "__version__":
        value = _version()
    elif name in _EXPORTS:
        value = getattr(_importlib.import_module(_EXPORTS[name]), name)
    elif name in _SUBPACKAGES:
        value = _importlib.import_module(f"{__name__}.{name}")
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__():
    """The module's names, the lazily imported ones included."""
    return sorted(set(globals()) | set(__all__) | set(_SUBPACKAGES))
