"""A first tour of vsmlab: build a design, look at one pose, then the whole workspace.

Run:  .venv/bin/python examples/quickstart.py
"""

import numpy as np

import vsmlab

# The paper's Figure 4 design: four legs with an SEA in every base joint.
mech = vsmlab.design("4R^RR", r=0.4, l=0.4, e=0.5)
print(mech.symbol, "legs:", mech.n_legs, "actuated coordinates p =", mech.p, "preload dimension:", mech.null_dim)

# One pose, first kinematic solution: Jacobians, condition index and the stiffness range.
cfg = vsmlab.configure(mech, [[0.1, 0.05]], solution=(1, 1, 1, 1), strict=True)
print("condition index:", cfg.condition[0])
res = vsmlab.stiffness_range(cfg)
print("ln det K_x  min %.4f  max %.4f  sv %.4f" % (res.minimum.lndet[0], res.maximum.lndet[0], res.sv[0]))
print("torques at the maximum:", np.round(res.maximum.torque[0], 3))

# The whole workspace: wssm is the mean of sv over the grid points of one kinematic solution.
w = vsmlab.wssm(mech, (1, 1, 1, 1), resolution=201)
print(f"wssm {w.wssm:.4f} over {w.points} points (area {w.area:.4f})")

# With an external load the general (SciPy) path is used; the springs must balance it.
loaded = vsmlab.stiffness_range(cfg, load=[5.0, -2.0])
print("with load (5, -2): min %.4f  max %.4f" % (loaded.minimum.lndet[0], loaded.maximum.lndet[0]))
