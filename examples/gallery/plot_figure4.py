"""
The paper's Figure 4: ``sv`` of ``4R^RR``
=========================================

The stiffness variation ``sv = ln det K_max - ln det K_min`` of the four-leg design ``4R^RR`` with
``r = l = 0.4``, ``e = 0.5``, kinematic solution 1-1-1-1, over its workspace, as in the paper's Figure 4.
:func:`vsmlab.viz.figure4` computes it on a grid fitted to the workspace (here 60 cells across, to keep the
build quick; ``vsmlab reproduce`` uses 300).
"""

import matplotlib.pyplot as plt

import vsmlab
from vsmlab.viz import figure4

res = vsmlab.wssm(vsmlab.design("4R^RR", r=0.4, l=0.4, e=0.5), (1, 1, 1, 1), resolution=61)
print(f"wssm {res.wssm:.3f} over {res.points} grid points (N = 61)")

fig = figure4(cells=60)
plt.figure(fig)  # vsmlab's figures are plain Figures: hand this one to pyplot to show it
plt.show()
