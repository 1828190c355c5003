"""The Numba-free closed forms of a measured law without a load (issue 23): a 1-D preload space (3R^RR) has both
extremes certified in NumPy (``_faces.ends_maximum`` then ``_faces.line_maximum``; ``_faces.cone_minimum`` with
``LndetProblem.numpy_points``), so a table of the noisy-law 3R^RR imports no Numba.

- the tables' NumPy Hermite interpolation equals the compiled one bit for bit;
- the NumPy point values, gradients and enclosures agree with the compiled loop's to round-off, and the enclosures
  hold the point values;
- ``line_maximum`` on the poses ``ends_maximum`` leaves open: certified, never beaten by a brute force of exact
  spring inverses, its value reproduced at its point, a pose alone equal to the pose in a batch;
- the minimum with NumPy point values equals the compiled one within the certificate, same flags;
- a stiffness range and a table of the noisy-law 3R^RR in a fresh interpreter import neither Numba nor the search.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import vsmlab
from vsmlab.analysis import preload_space
from vsmlab.analysis.certified import joint_tables
from vsmlab.analysis.certified._faces import cone_minimum, ends_maximum, line_maximum
from vsmlab.analysis.certified._kernels import hermite_values
from vsmlab.analysis.certified._problem import LndetProblem
from vsmlab.io import load_spring_csv

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
TOL = 1e-6
#: What a brute-force sample of exact inverses may pass a certified bound by (the tables' enclosures against exact
#: inverses differ by ~1e-13; a real excess would be 1e-6 or more).
EPS = 1e-10


def _law():
    return load_spring_csv(EXAMPLES / "noisy_spring.csv", fit="monotone")


@pytest.fixture(scope="module")
def noisy3():
    """3R^RR with the noisy law: its workspace at N = 201 (solution (1, 1, 1)), preload space, tables."""
    mech = vsmlab.design("3R^RR", spring=_law())
    ws = vsmlab.workspace(mech, (1, 1, 1), 201)
    sp = preload_space(ws.config)
    for_max, for_min, caps = joint_tables(mech)
    return mech, ws.config, sp, for_max, for_min, caps


def test_hermite_numpy_is_the_compiled_one():
    law = _law()
    rng = np.random.default_rng(3)
    for mech in (vsmlab.design("3R^RR"), vsmlab.design("3R^RR", spring=law)):
        for t in joint_tables(mech)[:2]:
            t = t[0]
            x = np.concatenate([rng.uniform(-1.2 * t.cap, 1.2 * t.cap, 50000), np.linspace(-t.cap, t.cap, 4097),
                                [0.0, -0.0, t.cap, -t.cap]])
            g, dg = t.value_and_slope(x)
            gc, dgc = np.empty(x.size), np.empty(x.size)
            hermite_values(t.values, t.slopes, t.h, t.cells, t.cap, x, gc, dgc, True)
            assert np.array_equal(g, gc) and np.array_equal(dg, dgc)
            assert np.array_equal(np.signbit(dg), np.signbit(dgc))  # the sign of a zero slope at -0.0 too
            assert np.array_equal(t.value(x), g)


@pytest.mark.parametrize("design_id", ["3R^RR", "4R^RR"])
def test_numpy_points_match_compiled(design_id):
    mech = vsmlab.design(design_id, spring=_law())
    sol = (1,) * len(mech.actuated)
    ws = vsmlab.workspace(mech, sol, 61)
    sp = preload_space(ws.config)
    for_max, for_min, caps = joint_tables(mech)
    N, p, d = sp.basis.shape
    rng = np.random.default_rng(5)
    pose = rng.integers(0, N, 4000)
    # points within F (a random direction, scaled to a random fraction of the distance to the nearest cap)
    v = rng.normal(size=(pose.size, d))
    t = np.abs(np.einsum("bpd,bd->bp", sp.basis[pose], v))
    u = v * (rng.uniform(0.0, 1.0, pose.size) / np.max(t / caps, axis=1))[:, None]
    for tables in (for_min, for_max):
        prob = LndetProblem(ws.config.A, sp.basis, np.zeros((N, p)), caps, tables, None)
        f_c, g_c = prob.point_gradient(pose, u)
        e_c = prob.point_enclosure(pose, u)
        zero = rng.random((pose.size, p)) < 0.2
        z_c = prob.point_enclosure(pose, u, zero)
        prob.numpy_points = True
        f_n, g_n = prob.point_gradient(pose, u)
        e_n = prob.point_enclosure(pose, u)
        z_n = prob.point_enclosure(pose, u, zero)
        scale = 1.0 + np.abs(f_c)
        assert np.max(np.abs(f_n - f_c) / scale) < 1e-12
        assert np.max(np.abs(g_n - g_c) / (1.0 + np.abs(g_c))) < 1e-9
        for a, b in zip(e_n + z_n, e_c + z_c):
            assert np.max(np.abs(a - b) / (1.0 + np.abs(b))) < 1e-9
        # the enclosures hold the point values and gradients
        assert np.all(e_n[0] <= f_n) and np.all(f_n <= e_n[1])
        assert np.all(e_n[2] <= g_n + 1e-12 * (1 + np.abs(g_n))) and np.all(g_n <= e_n[3] + 1e-12 * (1 + np.abs(g_n)))


def _exact_lndet(mech, A, tau):
    """ln det K_x at torques ``tau`` (M, p) from exact spring inverses (the law itself, not the tables)."""
    k = np.stack([c.joint.spring.stiffness(c.joint.spring.inverse(tau[:, j], clip=True))
                  for j, c in enumerate(mech.actuated)], axis=1)
    K = np.einsum("mpa,mp,mpb->mab", A, k, A)
    return np.linalg.slogdet(K)[1]


def test_line_maximum_certified_and_never_beaten(noisy3):
    mech, cfg, sp, for_max, _, caps = noisy3
    ends = ends_maximum(cfg.A, sp.basis, caps, for_max, TOL)
    open_ = np.flatnonzero(~ends.certified)
    assert open_.size > 0, "the test needs poses the ends leave open (the dip at the end)"
    idx = open_[np.linspace(0, open_.size - 1, min(12, open_.size)).astype(int)]
    res = line_maximum(cfg.A[idx], sp.basis[idx], caps, for_max, TOL, (ends.value[idx], ends.u[idx]))
    assert np.all(res.certified)
    assert np.all(res.bound - res.value <= TOL)
    n = sp.basis[idx, :, 0]
    u_end = np.min(caps / np.abs(n), axis=1)
    for r, i in enumerate(idx):
        # the whole line F = [-u_e, u_e], densely: no exact value above the bound
        u = np.linspace(-u_end[r], u_end[r], 40001)
        f = _exact_lndet(mech, np.repeat(cfg.A[i:i + 1], u.size, axis=0), n[r][None, :] * u[:, None])
        assert np.max(f) <= res.bound[r] + EPS
        # the value is the law's own at the reported point (the tables' point values are exact for this law)
        fu = _exact_lndet(mech, cfg.A[i:i + 1], n[r][None, :] * res.u[r, 0])
        assert abs(fu[0] - res.value[r]) <= 1e-9 * (1 + abs(res.value[r]))
    # a pose alone is the pose in the batch, bit for bit
    for r in (0, len(idx) - 1):
        i = idx[r:r + 1]
        alone = line_maximum(cfg.A[i], sp.basis[i], caps, for_max, TOL, (ends.value[i], ends.u[i]))
        for f in ("value", "u", "bound", "certified"):
            assert np.array_equal(getattr(alone, f)[0], getattr(res, f)[r])


def test_minimum_numpy_points_within_certificate(noisy3):
    _, cfg, sp, _, for_min, caps = noisy3
    idx = np.arange(0, sp.basis.shape[0], 7)
    A, B = cfg.A[idx], sp.basis[idx]
    numpy_ = cone_minimum(A, B, caps, for_min, TOL)  # the default on a 1-D preload space
    compiled = cone_minimum(A, B, caps, for_min, TOL, numpy_points=False)
    assert np.array_equal(numpy_.certified, compiled.certified) and np.all(numpy_.certified)
    # both bounds are valid: each pose's bound lies below the other run's value
    assert np.all(numpy_.bound <= compiled.value + EPS) and np.all(compiled.bound <= numpy_.value + EPS)
    assert np.max(np.abs(numpy_.value - compiled.value)) <= TOL


_NO_NUMBA = """
import sys
import vsmlab
from vsmlab.io import load_spring_csv
law = load_spring_csv({csv!r}, fit="monotone")
mech = vsmlab.design("3R^RR", spring=law)
{run}
bad = sorted(m for m in sys.modules if m.split(".")[0] in ("numba", "llvmlite") or m.endswith(("._kernels",
             "._driver", "._form_kernels")))
print("IMPORTED", bad)
"""


@pytest.mark.parametrize("run", [
    "rng = vsmlab.stiffness_range(vsmlab.workspace(mech, (1, 1, 1), 61).config)\nassert rng.certified.all()",
    "t = vsmlab.stiffness_table(mechanisms={'m': mech}, resolution=41, workers=1)\n"
    "assert all(r.certified for r in t.rows)",
], ids=["range", "table"])
def test_no_numba_imported(run):
    code = _NO_NUMBA.format(csv=str(EXAMPLES / "noisy_spring.csv"), run=run)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert "IMPORTED []" in out, out
