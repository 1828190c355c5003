"""Matplotlib figures: maps, stiffness ellipses, schematics, the paper's figures, the sweep plot.

Matplotlib is imported only in this subpackage; it imports the model, the analysis and the file writers,
never the command line, the report or the sweeps.  Every function builds
:class:`matplotlib.figure.Figure` objects directly (no ``pyplot`` and its global state), so it works
headless and never changes the backend a user chose.  A function that takes ``ax=`` draws into that axes
and returns the figure it belongs to; without it, a new figure is made.

Modules: ``_figure`` (figure files), ``_maps`` (workspace maps and stiffness ellipses), ``_schematics``
(mechanism schematics, the paper's Figures 1 and 3), ``_paper_figures`` (the paper's Figure 4),
``_sweep_plot`` (the figure of a design sweep), ``_orientation_maps`` (the reachable orientations of a
platform).  :func:`map_quantity`, :func:`well_conditioned_pose`,
``QUANTITIES`` and ``QUANTITY_LABELS`` are computed in :mod:`vsmlab.analysis` and re-exported here.

Maps (:func:`map_figure`, :func:`figure4`, :func:`sv_maps_figure`) are drawn by default on a grid fitted to
each workspace (:func:`vsmlab.analysis.workspace_fitted`, about 300 square cells across), and on the paper's
grid of ``wssm`` when given a ``resolution``; their titles say which.  Lengths are labelled in units of the
base-circle diameter.
"""

from ..analysis import MAP_QUANTITIES as QUANTITIES
from ..analysis import QUANTITY_LABELS, map_quantity, well_conditioned_pose
from ._explorer_figure import figure_bytes, pose_figure
from ._control import path_figure, reach_figure
from ._figure import FIGURE_FORMATS, figure_format, save_figure
from ._maps import map_figure, map_title, plot_map
from ._orientation_maps import plot_orientation_map, singular_splits
from ._paper_figures import figure4
from ._schematics import base_geometry_figure, design_overview, draw_mechanism
from ._spring_fit import spring_fit_figure
from ._sweep_plot import plot_sweep
from ._sv_maps import sv_maps_figure
from ._synthesis_plots import synthesis_comparison_figure, synthesis_convergence_figure, synthesis_pareto_figure

__all__ = [
    "QUANTITIES", "QUANTITY_LABELS", "FIGURE_FORMATS", "plot_map", "map_quantity", "map_figure", "figure4",
    "draw_mechanism", "well_conditioned_pose", "design_overview", "base_geometry_figure", "save_figure",
    "figure_format", "map_title", "plot_sweep", "sv_maps_figure", "reach_figure", "path_figure", "pose_figure", "figure_bytes",
    "plot_orientation_map", "singular_splits", "spring_fit_figure",
]
__all__ += ["synthesis_convergence_figure", "synthesis_pareto_figure", "synthesis_comparison_figure"]
