"""
Your own mechanism from a file
==============================

``examples/via-sea-passive.toml`` describes a new three-leg design: a VIA at the base of leg 1, an SEA
with a *measured* spring law at the base of leg 2, and a passive third leg of other lengths.  It is loaded
with :func:`vsmlab.load_mechanism`, drawn with :func:`vsmlab.viz.draw_mechanism` and mapped with
:func:`vsmlab.viz.map_quantity` / :func:`vsmlab.viz.plot_map`.  Only two coordinates are actuated, so there
is no preload space: only the VIA's co-contraction changes the stiffness, and ``sv`` is the VIA's constant
``ln((3 pi^2 - 5) / 5) = 1.594`` everywhere.
"""

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import vsmlab
from vsmlab.viz import draw_mechanism, map_quantity, plot_map

try:
    here = Path(__file__).resolve().parent
except NameError:  # sphinx-gallery runs the script in its own folder
    here = Path.cwd()
mech = vsmlab.load_mechanism(here.parent / "via-sea-passive.toml")
print(mech.name, "legs:", mech.n_legs, "p =", mech.p, "springs:", mech.spring_labels)

solution = (1, 1, 1)
ws, values, label, rng = map_quantity(mech, solution, "lndet-max", cells=60)
sv = rng.sv
print(f"{ws.points.shape[0]} points; sv from {np.nanmin(sv):.4f} to {np.nanmax(sv):.4f}")

fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.8), layout="constrained")
draw_mechanism(mech, solution, ax=ax, title="via-sea-passive.toml")
plot_map(ws, values, label=label, ax=bx, title="max ln det K_x, solution 1-1-1")
plt.show()
