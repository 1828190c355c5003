"""
Table 1: ours against the paper's
=================================

:func:`vsmlab.stiffness_table` computes ``wssm`` for every design and kinematic solution, laid out like the
paper's Table 1; :func:`vsmlab.analysis.paper_table1` holds the paper's numbers as printed.  The VIA rows
(``R^2RR+R^RR``, ``2R^2RR``) match exactly, ``ln((3 pi^2 - 5) / 5)`` and twice it; the others do not, under
either reading of the preload space (SPEC section 9).  Here geometry A on a grid of N = 61 points per axis
(the paper's N = 201 moves the entries by about 0.01; ``vsmlab reproduce`` uses it).
"""

import matplotlib.pyplot as plt
import numpy as np

import vsmlab
from vsmlab.analysis import paper_table1

ours = vsmlab.stiffness_table(resolution=61, workers=1)  # geometry A (r = 0.5, l = 0.25, e = 0.5)
paper = {(row.design, tuple(row.solution)): row.wssm for row in paper_table1()["A"].rows}

labels, a, b = [], [], []
for row in ours.rows:
    p = paper.get((row.design, tuple(row.solution)))
    if p is None or row.wssm is None or not np.isfinite(p):
        continue
    labels.append(f"{row.design} {'-'.join(map(str, row.solution))}")
    a.append(p)
    b.append(row.wssm)
a, b = np.array(a), np.array(b)
print(f"{len(a)} cells; |ours - paper| <= 0.05 in {np.count_nonzero(np.abs(a - b) <= 0.05)}, "
      f"largest difference {np.max(np.abs(a - b)):.3f}")

y = np.arange(len(labels))
fig, ax = plt.subplots(figsize=(8, 9), layout="constrained")
ax.barh(y - 0.2, a, height=0.4, label="paper (as printed)")
ax.barh(y + 0.2, b, height=0.4, label="vsmlab, consistent preload, N = 61")
ax.set_yticks(y, labels, fontsize=7)
ax.invert_yaxis()
ax.set(xlabel="wssm", title="Table 1, geometry A")
ax.legend(loc="lower right")
plt.show()
