"""The closed-form minimum's Newton iterations and the symmetric maximum's interior for a measured law
(``_faces.cone_minimum``, ``_faces.split_maximum``; the noisy spring of ``examples/noisy_spring.csv``, monotone fit):
what they save changes no result.

- The cones whose tangent bound passes their pose's best value stop iterating (``_CONE_PRUNE``): bit for bit the
  result of iterating every cone to the end.
- A Newton step reuses the gradient its accepted point came with: the same numbers as
  :meth:`LndetProblem.gradient_hessian`; the 1-D pseudo-inverse is ``np.linalg.pinv``'s, bit for bit.
- Without a load the interior of the maximum is searched over its half ``u_0 >= 0``: the same maximum, within
  the certificate, certified where the whole interior's search is.
- The 2-D cones' Newton steps read the law's interpolated point values, the bounds its exact ones: the minima of
  steps on the exact values to 1e-10, the same poses certified.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import vsmlab
from vsmlab.analysis import preload_space
from vsmlab.analysis.certified import joint_tables
from vsmlab.analysis.certified import _faces
from vsmlab.analysis.certified._problem import LndetProblem
from vsmlab.io import load_spring_csv

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
TOL = 1e-6


def _setup(design_id, legs, n, seed):
    mech = vsmlab.design(design_id, spring=load_spring_csv(EXAMPLES / "noisy_spring.csv", fit="monotone"))
    sols = [(1,) * legs, (2,) + (1,) * (legs - 1)]
    parts = []
    for k, sol in enumerate(sols):
        ws = vsmlab.workspace(mech, sol, 201)
        idx = np.sort(np.random.default_rng(seed + k).choice(ws.n_points, size=n, replace=False))
        parts.append(vsmlab.configure(mech, ws.points[idx], sol))
    cfg = type(parts[0]).concatenate(parts)
    _, for_min, caps = joint_tables(mech)
    for_max = joint_tables(mech)[0]
    return mech, cfg, preload_space(cfg), for_max, for_min, caps


@pytest.fixture(scope="module", params=[("3R^RR", 3), ("4R^RR", 4)], ids=["3R^RR", "4R^RR"])
def case(request):
    design_id, legs = request.param
    return _setup(design_id, legs, 150, seed=11 * legs)


def _fields(res):
    return [res.value, res.u, res.bound, res.gap, res.feasible, res.certified]


def test_pruned_cones_give_the_result_of_iterating_every_cone(case, monkeypatch):
    mech, cfg, space, _, for_min, caps = case
    pruned = _faces.cone_minimum(cfg.A, space.basis, caps, for_min, TOL)
    monkeypatch.setattr(_faces, "_CONE_PRUNE", np.inf)  # no cone ever passes best + inf: none stops early
    full = _faces.cone_minimum(cfg.A, space.basis, caps, for_min, TOL)
    for a, b in zip(_fields(pruned), _fields(full)):
        np.testing.assert_array_equal(a, b)
    assert np.mean(pruned.certified) > 0.9  # the closed form settles most poses (else the test shows little)


def test_a_pose_alone_equals_the_pose_in_the_batch(case):
    mech, cfg, space, _, for_min, caps = case
    batch = _faces.cone_minimum(cfg.A, space.basis, caps, for_min, TOL)
    for i in (0, 7, cfg.n_poses - 1):
        alone = _faces.cone_minimum(cfg.A[i:i + 1], space.basis[i:i + 1], caps, for_min, TOL)
        for a, b in zip(_fields(alone), _fields(batch)):
            np.testing.assert_array_equal(a, b[i:i + 1])


def test_the_reused_gradient_gives_gradient_hessians_numbers(case):
    mech, cfg, space, _, for_min, caps = case
    N, p, d = space.basis.shape
    prob = LndetProblem(cfg.A, space.basis, np.zeros((N, p)), caps, for_min, None)
    rng = np.random.default_rng(3)
    pose = np.arange(N)
    u = rng.uniform(-0.3, 0.3, (N, d)) * (caps[0] / np.max(np.abs(space.basis), axis=(1, 2)))[:, None]
    h = 1e-7 * np.max(np.abs(u), axis=1) + 1e-9
    _, g_ref, H_ref = prob.gradient_hessian(pose, u, h)
    g_known = prob.point_gradient(pose, u)[1]
    known = rng.uniform(size=N) < 0.5
    g, H = _faces._gradient_hessian(prob, pose, u, h, np.where(known[:, None], g_known, np.nan), known)
    np.testing.assert_array_equal(g, g_ref)
    np.testing.assert_array_equal(H, H_ref)


def test_the_1d_pseudo_inverse_is_pinvs():
    rng = np.random.default_rng(0)
    h = np.concatenate([rng.normal(size=200) * 10.0 ** rng.uniform(-30, 30, 200), [0.0, -0.0, 1e-300, -1e-140, 1e-130, -1e130, 1e131]])
    H = h[:, None, None]
    ref = np.linalg.pinv(H)
    np.testing.assert_array_equal(_faces._pseudo_inverse(H), ref)


@pytest.fixture(scope="module")
def case_2d():
    """4R^RR alone: a 1-D preload space's maximum is the ends' closed form, with no interior to halve."""
    return _setup("4R^RR", 4, 150, seed=44)


def test_the_interior_of_the_symmetric_maximum_over_its_half(case_2d, monkeypatch):
    mech, cfg, space, for_max, _, caps = case_2d
    assert space.basis.shape[2] == 2
    half = _faces.split_maximum(cfg.A, space.basis, space.particular, caps, for_max, TOL, symmetric=True)
    whole = _faces.split_maximum(cfg.A, space.basis, space.particular, caps, for_max, TOL, symmetric=False)
    assert np.array_equal(half.certified, whole.certified) and np.all(half.certified)
    # each certified interval holds the other's value
    assert np.all(half.value <= whole.bound + 1e-12) and np.all(whole.value <= half.bound + 1e-12)
    assert np.all(np.abs(half.value - whole.value) <= TOL)


def test_the_compiled_steps_keep_the_numpy_loops_results(case):
    """``cone_newton`` (the compiled steps and pruning of a 2-D cone minimum) against the NumPy loop with NumPy
    point values: the same minima to round-off, each within the other's certificate, certified alike."""
    mech, cfg, space, _, for_min, caps = case
    compiled = _faces.cone_minimum(cfg.A, space.basis, caps, for_min, TOL, numpy_points=False)
    loop = _faces.cone_minimum(cfg.A, space.basis, caps, for_min, TOL, numpy_points=True)
    both = compiled.certified & loop.certified
    assert np.mean(both) > 0.9
    np.testing.assert_allclose(compiled.value[both], loop.value[both], rtol=0, atol=1e-9)
    assert np.all(compiled.value[both] >= loop.bound[both] - 1e-12)
    assert np.all(loop.value[both] >= compiled.bound[both] - 1e-12)
    assert abs(int(compiled.certified.sum()) - int(loop.certified.sum())) <= max(2, cfg.n_poses // 100)


def test_the_steps_interpolated_values_keep_the_exact_steps_results(case_2d, monkeypatch):
    """The 2-D cones' Newton steps read a measured law's interpolated point values (``LndetProblem.packed_interpolated``), the
    bounds its exact ones: the same minima to 1e-10 as steps on the exact values, the bounds still valid (each
    result within the other's certificate) and the same poses certified; the pack itself is left exact."""
    mech, cfg, space, _, for_min, caps = case_2d  # 2-D cones: the compiled steps (1-D ones run the NumPy loop)
    assert space.basis.shape[2] == 2
    prob = LndetProblem(cfg.A, space.basis, np.zeros(cfg.A.shape[:1] + (len(caps),)), caps, for_min, None)
    exact = prob.packed
    kinds = exact[10][0].copy()
    assert np.any(kinds == 1)  # the noisy law's table has exact point values (else the test shows nothing)
    steps = prob.packed_interpolated
    assert not np.any(steps[10][0]) and np.array_equal(exact[10][0], kinds)
    assert all(a is b for a, b in zip(steps[:10], exact[:10]))
    interpolated = _faces.cone_minimum(cfg.A, space.basis, caps, for_min, TOL)
    monkeypatch.setattr(LndetProblem, "packed_interpolated", property(lambda self: self.packed))
    exact_steps = _faces.cone_minimum(cfg.A, space.basis, caps, for_min, TOL)
    np.testing.assert_array_equal(interpolated.certified, exact_steps.certified)
    both = interpolated.certified
    assert np.mean(both) > 0.9
    np.testing.assert_allclose(interpolated.value[both], exact_steps.value[both], rtol=0, atol=1e-10)
    assert np.all(interpolated.value[both] >= exact_steps.bound[both] - 1e-12)
    assert np.all(exact_steps.value[both] >= interpolated.bound[both] - 1e-12)
