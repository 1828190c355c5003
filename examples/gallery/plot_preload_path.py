"""
The preload along a path
========================

:func:`vsmlab.analysis.preload_path` keeps a target stiffness along a path of poses: here
``ln det K_x = 9`` for ``4R^RR`` (``r = l = 0.4``, ``e = 0.5``) along a straight line across the workspace.
Every row continues from the previous one (its preload nearest to the previous row's), so the motor
positions move continuously; a spring deflection jump above the threshold would be marked.
:func:`vsmlab.viz.path_figure` draws the motors and the achieved stiffness (``vsmlab preload --path``).
"""

import matplotlib.pyplot as plt
import numpy as np

import vsmlab
from vsmlab.analysis import preload_path
from vsmlab.viz import path_figure

mech = vsmlab.design("4R^RR", r=0.4, l=0.4, e=0.5)
solution = (1, 1, 1, 1)
pts = np.column_stack([np.linspace(-0.15, 0.15, 16), np.linspace(-0.05, 0.1, 16)])
cfg = vsmlab.configure(mech, pts, solution)
path = preload_path(cfg, target={"lndet": np.full(len(pts), 9.0)})
res = path.result
print(f"{int(res.valid.sum())} of {len(pts)} rows in the workspace, {int(res.reachable.sum())} reach the target, "
      f"{int(path.jumped.sum())} jumps; largest deflection change {np.nanmax(path.jump):.3f} rad")

s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))]
fig = path_figure(s, res.motor, [f"motor {m}" for m in mech.spring_labels], res.lndet[:, None],
                  np.full((len(pts), 1), 9.0), target_label="ln det K_x", jumps=path.jumped,
                  reachable=res.reachable | ~res.valid, title="4R^RR, solution 1-1-1-1: ln det K_x = 9 along a line")
plt.figure(fig)  # vsmlab's figures are plain Figures: hand this one to pyplot to show it
plt.show()
