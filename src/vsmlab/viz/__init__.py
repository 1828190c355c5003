"""Matplotlib figures: maps, stiffness ellipses, schematics, the paper's figures.

Matplotlib is imported only in this subpackage.
"""

from ._plotting import (QUANTITIES, QUANTITY_LABELS, FIGURE_FORMATS, plot_map, map_quantity, map_figure, figure4, draw_mechanism, well_conditioned_pose, design_overview, base_geometry_figure, save_figure, figure_format, map_title)

__all__ = ['QUANTITIES', 'QUANTITY_LABELS', 'FIGURE_FORMATS', 'plot_map', 'map_quantity', 'map_figure', 'figure4', 'draw_mechanism', 'well_conditioned_pose', 'design_overview', 'base_geometry_figure', 'save_figure', 'figure_format', 'map_title']
