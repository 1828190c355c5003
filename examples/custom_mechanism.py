"""A user-defined mechanism in Python: three legs, one VIA, SEAs with a cubic law, unequal links.

Run:  .venv/bin/python examples/custom_mechanism.py
"""

import vsmlab
from vsmlab import SEA, VIA, Leg, Mechanism, Passive
from vsmlab.model import CubicSpring

hard = CubicSpring(k1=4.0, k3=2.0, gamma_max=2.0)
legs = (
    Leg((0.0, 0.5), r=0.45, l=0.35, base_joint=VIA(vsmlab.paper_spring()), elbow_joint=Passive()),
    Leg((-0.433, -0.25), r=0.45, l=0.35, base_joint=SEA(hard), elbow_joint=Passive()),
    Leg((0.433, -0.25), r=0.5, l=0.3, base_joint=SEA(hard), elbow_joint=Passive()),
)
mech = Mechanism(legs, name="VIA+2 cubic SEAs")
print(mech.symbol, "p =", mech.p, "springs:", ", ".join(mech.spring_labels))
# The VIA lies in the 1-D preload space, so the general optimiser runs (a few poses per second):
# a coarse grid keeps this example quick.
res = vsmlab.wssm(mech, (1, 1, 1), resolution=25, progress=True)
print(f"wssm {res.wssm:.4f} over {res.points} points, method {res.range.method}")
