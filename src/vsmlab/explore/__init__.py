"""``vsmlab explore``: an interactive explorer in the browser (Bokeh server, the ``explore`` extra).

A user picks a design and a kinematic solution, sets ``r``, ``l``, ``e``, sees the workspace map of a
quantity recomputed as a slider moves, clicks or drags the end-effector and sees the mechanism in that pose,
its min, max and current stiffness ellipses, joint torques and spring deflections against their limits,
moves the preload within its feasible set, sets a load and downloads the figure, the numbers and the
mechanism.

Modules: ``_state`` (what the page computes, plain functions, no Bokeh), ``_drawing`` (the shapes it draws),
``_downloads`` (the files it gives), ``_app`` (the Bokeh page and its callbacks), ``_server`` (the local
server).  Bokeh is imported only in this subpackage, and only when the page or the server is made: the
facade imports ``_app`` and ``_server`` lazily, so ``vsmlab.explore`` computes without Bokeh.
"""

import importlib as _importlib

from ._state import (FILE_DESIGN, GRIDS, DEFAULT_N, MapResult, PoseState, compute_map, compute_pose,
                     explorer_mechanism, error_line, initial_pose, quantities, canonical_basis, preload_ranges)
from ._downloads import DOWNLOADS, download

_LAZY = {"Explorer": "._app", "ExplorerOptions": "._app", "make_document": "._app", "numbers_html": "._app",
         "status_html": "._app", "serve": "._server", "make_server": "._server", "free_port": "._server",
         "ADDRESS": "._server", "DEFAULT_PORT": "._server"}

__all__ = ["FILE_DESIGN", "GRIDS", "DEFAULT_N", "MapResult", "PoseState", "compute_map", "compute_pose",
           "explorer_mechanism", "error_line", "initial_pose", "quantities", "canonical_basis", "preload_ranges",
           "DOWNLOADS", "download", *_LAZY]


def __getattr__(name):
    """The Bokeh parts (page, server) on first use (PEP 562)."""
    if name in _LAZY:
        value = getattr(_importlib.import_module(_LAZY[name], __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
