"""design() builds the paper's law once per process and shares it (issue 23): the same law, by value, as before."""

import pickle

import numpy as np

import vsmlab
from vsmlab.model import DESIGN_IDS, LinearSpring, design, paper_spring


def test_every_design_without_a_law_shares_one_paper_law():
    laws = {id(c.joint.spring) for d in DESIGN_IDS for c in design(d).actuated}
    assert len(laws) == 1
    law = design("3R^RR").actuated[0].joint.spring
    assert law == paper_spring() and law is not paper_spring()  # paper_spring() itself still builds a new one


def test_the_shared_law_behaves_as_a_new_one():
    shared = design("2R^2RR").actuated[0].joint.spring
    fresh = paper_spring()
    g = np.linspace(-np.pi, np.pi, 101)
    for method in ("torque", "stiffness", "curvature", "energy"):
        assert np.array_equal(getattr(shared, method)(g), getattr(fresh, method)(g)), method
    tau = np.linspace(-fresh.torque_max, fresh.torque_max, 101)
    assert np.array_equal(shared.inverse(tau), fresh.inverse(tau))
    assert pickle.loads(pickle.dumps(design("4R^RR"))).actuated[0].joint.spring == fresh


def test_a_given_law_is_used_as_given():
    law = LinearSpring(k=3.0, gamma_max=1.0)
    assert all(c.joint.spring is law for c in design("4R^RR", spring=law).actuated)
    assert vsmlab.design("4R^RR").actuated[0].joint.spring == paper_spring()
