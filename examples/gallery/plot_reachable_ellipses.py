"""
The reachable stiffness ellipses at a pose
==========================================

At a pose the preload moves ``K_x`` within a set.  For every direction ``d`` the certified minimum and
maximum of the directional stiffness ``k_d = d^T K_x d`` over the preload bound it: ``sqrt(max k_d)`` is the
support function of the convex hull of every reachable stiffness ellipse (red) and ``sqrt(min k_d)`` that of
the largest convex set inside all of them (blue); grey: sample reachable ellipses.
:func:`vsmlab.analysis.stiffness_envelope` computes it, :func:`vsmlab.viz.reach_figure` draws it
(``vsmlab reach`` on the command line).
"""

import matplotlib.pyplot as plt

import vsmlab
from vsmlab.analysis import stiffness_envelope
from vsmlab.viz import reach_figure

mech = vsmlab.design("4R^RR", r=0.4, l=0.4, e=0.5)
solution = (1, 1, 1, 1)
cfg = vsmlab.configure(mech, [[0.05, 0.0]], solution, strict=True)
env = stiffness_envelope(cfg, directions=60)
print(f"k_d along x: {env.kdir_min[0, 0]:.2f} to {env.kdir_max[0, 0]:.2f}; certified: {bool(env.certified.all())}")

fig = reach_figure(env, mechanism=mech, solution=solution)
plt.figure(fig)  # vsmlab's figures are plain Figures: hand this one to pyplot to show it
plt.show()
