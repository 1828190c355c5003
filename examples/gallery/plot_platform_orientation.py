"""
A 3-DOF platform: the orientation map
=====================================

Attach the legs of ``4R^RR`` to a platform of radius ``a = 0.1`` (SPEC section 12): the pose is
``(x, y, phi)``, ``K_x`` is 3x3, and the preload space has dimension ``p - 3 = 1``.
:func:`vsmlab.analysis.orientation_map` samples ``phi`` every 2 degrees at each grid point and keeps the
longest run of reachable orientations; :func:`vsmlab.viz.plot_orientation_map` shows its span and centre.
"""

import matplotlib.pyplot as plt
import numpy as np

import vsmlab
from vsmlab.analysis import orientation_map
from vsmlab.viz import plot_orientation_map

mech = vsmlab.design("4R^RR", r=0.4, l=0.4, e=0.5, platform=0.1)
cfg = vsmlab.configure(mech, [[0.05, -0.03, np.radians(10.0)]], (1, 1, 1, 1), strict=True)
rng = vsmlab.stiffness_range(cfg)
print("K_x at (0.05, -0.03, 10 deg), maximum:\n", np.round(rng.maximum.K[0], 2))
print(f"sv there: {rng.sv[0]:.4f}")

om = orientation_map(mech, (1, 1, 1, 1), resolution=41)
print(f"largest reachable span of phi: {np.degrees(np.nanmax(om.span)):.0f} degrees (sampled every 2 degrees)")
fig = plot_orientation_map(om)
plt.figure(fig)  # vsmlab's figures are plain Figures: hand this one to pyplot to show it
plt.show()
