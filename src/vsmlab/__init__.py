"""Stiffness analysis and design of planar variable stiffness mechanisms (vsmlab).

The model is that of Stoeffler, Kumar and Müller, *A Comparative Study on 2-DOF Variable Stiffness
Mechanisms* (``docs/SPEC.md`` in the source tree says how vsmlab reads it).  The main entry points, from what
a mechanism is to what it can do:

- :func:`design` (the paper's six designs) or :class:`Mechanism` / :class:`Leg` with :class:`SEA`,
  :class:`VIA` and :class:`Passive` joints (your own), or :func:`load_mechanism` (a TOML file, written by
  :func:`dump_mechanism`);
- spring laws: :func:`paper_spring` (``5 sin(gamma) + gamma^3``), :class:`SineCubicSpring`,
  :class:`LinearSpring`, :class:`CubicSpring`, :class:`ExponentialSpring`, :class:`MeasuredSpring`;
- :func:`configure`: inverse kinematics and Jacobians ``A = d q_a / d x`` at a batch of poses;
- :func:`workspace`: the grid points that every leg reaches and that pass the condition filter;
- :func:`cartesian_stiffness`: ``K_x = A^T K_q A`` (plus the optional geometric term);
- :func:`stiffness_range`: the minimum and maximum ``ln det K_x`` the preload can reach at each pose;
- :func:`wssm`, :func:`stiffness_table`: the paper's stiffness variation metric and its Table 1;
- :func:`sweep`: ``wssm`` and workspace area over grids of geometries, on Dask.

Subpackages: :mod:`vsmlab.model` (what a mechanism is), :mod:`vsmlab.analysis` (what it does),
:mod:`vsmlab.io` (files), :mod:`vsmlab.viz` (figures, Matplotlib), :mod:`vsmlab.sweeps`,
:mod:`vsmlab.report` and :mod:`vsmlab.cli`.  Every error vsmlab raises on bad input derives from
:class:`VsmlabError` (:mod:`vsmlab.errors`).

Examples
--------
>>> import vsmlab
>>> res = vsmlab.wssm(vsmlab.design("2R^2RR"), (1, 1), resolution=21)
>>> round(res.wssm, 4), res.points
(3.1873, 22)
"""

from importlib.metadata import PackageNotFoundError, version as _version

from .analysis import (Configuration, StiffnessExtreme, StiffnessRange, StiffnessTable, Workspace, WssmResult,
                       cartesian_stiffness, configure, stiffness_range, stiffness_table, workspace, wssm)
from .errors import VsmlabError
from .io import dump_mechanism, load_mechanism
from .model import (DESIGN_IDS, PAPER_GEOMETRIES, SEA, VIA, CubicSpring, ExponentialSpring, Leg, LinearSpring,
                    MeasuredSpring, Mechanism, Passive, SineCubicSpring, SpringLaw, design, paper_spring, solutions,
                    symmetric_bases)
from .sweeps import sweep

try:
    __version__ = _version("vsmlab")
except PackageNotFoundError:  # running from a source tree without installation
    __version__ = "0.0.0+unknown"

__all__ = [
    "DESIGN_IDS", "PAPER_GEOMETRIES", "design", "VsmlabError", "dump_mechanism", "load_mechanism", "SEA", "VIA",
    "Passive", "Configuration", "configure", "Leg", "Mechanism", "solutions", "symmetric_bases", "StiffnessTable",
    "WssmResult", "stiffness_table", "wssm", "StiffnessExtreme", "StiffnessRange", "stiffness_range",
    "CubicSpring", "ExponentialSpring", "LinearSpring", "MeasuredSpring", "SineCubicSpring", "SpringLaw",
    "paper_spring", "cartesian_stiffness", "sweep", "Workspace", "workspace", "__version__",
]
