"""
Stiffness by direction over the workspace
=========================================

How much can the preload change the stiffness along a given direction?  The map quantity ``kdir-range``
is the span ``max k_d - min k_d`` of ``k_d = d^T K_x d`` over the preload at each pose, certified like
``ln det`` (SPEC section 11); here along 30 degrees from the x axis for ``3R^RR`` (geometry A), next to
the span of the smaller principal stiffness, ``lambda-min-range``.
"""

import matplotlib.pyplot as plt

import vsmlab
from vsmlab.viz import map_quantity, plot_map

mech = vsmlab.design("3R^RR")
solution = (1, 1, 1)
ws, span, label, rng = map_quantity(mech, solution, "kdir-range", cells=50, direction=30.0)
ws2, span2, label2, _ = map_quantity(mech, solution, "lambda-min-range", cells=50)
print(f"{ws.points.shape[0]} points; k_d span along 30 degrees from {span.min():.1f} to {span.max():.1f}")

fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.8), layout="constrained")
plot_map(ws, span, label=label, ax=ax, title="kdir-range along 30 degrees")
plot_map(ws2, span2, label=label2, ax=bx, title="lambda-min-range")
plt.show()
