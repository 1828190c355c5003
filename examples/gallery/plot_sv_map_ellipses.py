"""
A stiffness map with its ellipses
=================================

:func:`vsmlab.viz.map_figure` draws a quantity over the workspace of one kinematic solution, here ``sv``
of the three-leg design ``3R^RR`` (geometry A), with the minimum and maximum stiffness ellipses at a few
poses (a scale circle in the corner gives their units).  The grid is fitted to the workspace: 80 square
cells across its bounding box.
"""

import matplotlib.pyplot as plt

import vsmlab
from vsmlab.viz import map_figure

mech = vsmlab.design("3R^RR")
fig = map_figure(mech, (1, 1, 1), "sv", ellipses=True, cells=80)
plt.figure(fig)  # vsmlab's figures are plain Figures: hand this one to pyplot to show it
plt.show()
