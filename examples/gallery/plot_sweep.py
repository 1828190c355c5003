"""
A sweep over the geometry
=========================

:func:`vsmlab.sweep` computes ``wssm`` and the workspace area over a grid of geometries ``(r, l)``, on Dask
(a local cluster by default, or ``scheduler="tcp://host:port"``), resumably into a CSV file.  Here a small
serial sweep of ``3R^RR`` (3 x 3 geometries, N = 41) in this process, and :func:`vsmlab.viz.plot_sweep`:
``wssm`` against the area of each kinematic solution, with the Pareto front.
"""

import matplotlib.pyplot as plt

import vsmlab
from vsmlab.viz import plot_sweep

result = vsmlab.sweep("3R^RR", r=[0.3, 0.45, 0.6], l=[0.2, 0.35, 0.5], e=[0.5], resolution=41,
                      solutions=[(1, 1, 1)], scheduler="serial")
print(f"{result.computed} geometries computed in {result.seconds:.2f} s")
best = max((row for row in result.rows if row.wssm is not None), key=lambda row: row.wssm)
print(f"largest wssm {best.wssm:.3f} at r = {best.r}, l = {best.l} (area {best.area:.3f})")
fig = plot_sweep(result)
plt.figure(fig)  # vsmlab's figures are plain Figures: hand this one to pyplot to show it
plt.show()
