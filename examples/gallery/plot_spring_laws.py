"""
Spring laws: torque and stiffness
=================================

A spring law ``s(gamma)`` maps the deflection to the torque; the joint stiffness is ``s'(gamma)``.  The
paper's law is ``s = 5 sin(gamma) + gamma^3`` on ``|gamma| <= pi`` (SPEC section 8: the paper prints a
product, which is not odd).  vsmlab also has linear, cubic and exponential (``k sinh(a gamma)``) laws, and a
measured law from samples (PCHIP), here the paper's law sampled in ``examples/paper_spring.csv``.  Every
law is checked to be odd, strictly increasing and finite when it is built.
"""

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import vsmlab
from vsmlab.io import load_spring_csv

try:
    here = Path(__file__).resolve().parent
except NameError:  # run by sphinx-gallery, which sets the working directory to the script's folder
    here = Path.cwd()
measured = load_spring_csv(here.parent / "paper_spring.csv")

laws = {
    "paper: 5 sin(g) + g^3": vsmlab.paper_spring(),
    "linear, k = 5": vsmlab.LinearSpring(k=5.0, gamma_max=np.pi),
    "cubic": vsmlab.CubicSpring(k1=5.0, k3=1.0, gamma_max=np.pi),
    "exponential 5/1.2 sinh(1.2 g)": vsmlab.ExponentialSpring(k=5.0 / 1.2, a=1.2, gamma_max=np.pi),
    "measured (paper_spring.csv)": measured,
}

fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 4), layout="constrained")
for name, law in laws.items():
    g = np.linspace(-law.gamma_max, law.gamma_max, 301)
    style = dict(ls="--", lw=2.5, alpha=0.6) if law is measured else {}
    ax.plot(g, law.torque(g), label=name, **style)
    bx.plot(g, law.stiffness(g), label=name, **style)
    print(f"{name:32s} s(gamma_max) = {float(law.torque(law.gamma_max)):8.4f}   s'(0) = {float(law.stiffness(0.0)):.4f}")
ax.set(xlabel="deflection gamma (rad)", ylabel="torque s(gamma)", title="torque")
bx.set(xlabel="deflection gamma (rad)", ylabel="stiffness s'(gamma)", title="stiffness")
ax.legend(fontsize=8)
plt.show()
