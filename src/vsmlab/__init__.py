"""vsmlab: stiffness analysis and design of planar variable stiffness mechanisms.

The main entry points, from what a mechanism is to what it can do:

- :func:`design` (the paper's six designs) or :class:`Mechanism` / :class:`Leg` (your own), or
  :func:`load_mechanism` (a TOML file);
- :func:`configure`: inverse kinematics and Jacobians at a batch of poses;
- :func:`cartesian_stiffness`: ``K_x = A^T K_q A`` (plus the optional geometric term);
- :func:`stiffness_range`: the minimum and maximum ``ln det K_x`` the preload can reach at each pose;
- :func:`wssm`, :func:`stiffness_table`: the paper's stiffness variation metric and its Table 1;
- :func:`sweep`: ``wssm`` and workspace area over grids of geometries, on Dask.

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
