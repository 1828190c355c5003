"""vsmlab: stiffness analysis and design of planar variable stiffness mechanisms."""

from importlib.metadata import PackageNotFoundError, version as _version

from .designs import DESIGN_IDS, PAPER_GEOMETRIES, design
from .errors import VsmlabError
from .joints import SEA, VIA, Passive
from .kinematics import Configuration, configure
from .mechanism import Leg, Mechanism, solutions, symmetric_bases
from .springs import (CubicSpring, ExponentialSpring, LinearSpring, SineCubicSpring, SpringLaw,
                      paper_spring)
from .stiffness import cartesian_stiffness
from .workspace import Workspace, workspace

try:
    __version__ = _version("vsmlab")
except PackageNotFoundError:  # running from a source tree without installation
    __version__ = "0.0.0+unknown"

__all__ = [
    "DESIGN_IDS", "PAPER_GEOMETRIES", "design", "VsmlabError", "SEA", "VIA", "Passive", "Configuration",
    "configure", "Leg", "Mechanism", "solutions", "symmetric_bases", "CubicSpring", "ExponentialSpring",
    "LinearSpring", "SineCubicSpring", "SpringLaw", "paper_spring", "cartesian_stiffness", "Workspace",
    "workspace", "__version__",
]
