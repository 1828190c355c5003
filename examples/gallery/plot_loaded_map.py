"""
Under a load: feasibility and the certificate
=============================================

With a load ``f`` on the end-effector the springs must balance it, ``A^T tau = f``: the stiffness range
shrinks and some poses cannot hold the load at all (*infeasible*, left blank and out of ``wssm``).  The
extremes then come from vsmlab's certified branch and bound: each point carries a bound and a ``gap``
(at most ``1e-6`` in ``ln det`` unless ``certified`` is false).  Here ``sv`` of ``3R^RR`` (geometry A)
without a load and under ``f = (0, -5)``, on the same fitted grid.
"""

import matplotlib.pyplot as plt
import numpy as np

import vsmlab
from vsmlab.viz import map_quantity, plot_map

mech = vsmlab.design("3R^RR")
solution = (1, 1, 1)
ws0, sv0, label, _ = map_quantity(mech, solution, "sv", cells=60)
ws1, sv1, _, rng = map_quantity(mech, solution, "sv", cells=60, load=(0.0, -5.0))

feasible = np.isfinite(sv1)
print(f"{ws1.points.shape[0]} workspace points, {np.count_nonzero(~feasible)} cannot hold the load")
print(f"mean sv without load {np.mean(sv0):.4f}, under (0, -5) {np.mean(sv1[feasible]):.4f}")
print(f"largest certificate gap {np.max(rng.gap[feasible]):.2e}, all certified: {bool(np.all(rng.certified))}")

fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.8), layout="constrained")
vmin, vmax = np.nanmin(np.r_[sv0, sv1]), np.nanmax(np.r_[sv0, sv1])
plot_map(ws0, sv0, label=label, ax=ax, title="sv, no load", vmin=vmin, vmax=vmax)
plot_map(ws1, sv1, label=label, ax=bx, title="sv under the load (0, -5)", vmin=vmin, vmax=vmax)
plt.show()
