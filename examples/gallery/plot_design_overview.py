"""
The six designs of the paper
============================

The paper compares six 2-DOF designs: two legs with a VIA (double arrow, two antagonistic springs) or
SEAs (single arrow) at the bases and elbows, and three or four legs with an SEA at every base.
:func:`vsmlab.viz.design_overview` draws them as in the paper's Figure 1, each in a well-conditioned pose
of its first kinematic solution (geometry A: ``r = 0.5``, ``l = 0.25``, ``e = 0.5``).
"""

import matplotlib.pyplot as plt

import vsmlab
from vsmlab.viz import design_overview

for design_id in vsmlab.DESIGN_IDS:
    mech = vsmlab.design(design_id)
    print(f"{design_id:12s} legs {mech.n_legs}  actuated coordinates p = {mech.p}  preload dimension {mech.null_dim}")

fig = design_overview()
plt.figure(fig)  # vsmlab's figures are plain Figures: hand this one to pyplot to show it
plt.show()
