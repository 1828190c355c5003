"""Joint types (SPEC section 1): passive, SEA and VIA joints, their torques, stiffnesses and capacities,
the VIA co-contraction interval and antagonist, and building joints by name."""

import math

import numpy as np
import pytest

from vsmlab.errors import InputError, JointError
from vsmlab.model import (JOINT_KINDS, SEA, VIA, CubicSpring, ExponentialSpring, Joint, LinearSpring, Passive,
                          joint_from_name, paper_spring)

LAWS = [paper_spring(), CubicSpring(k1=2.0, k3=0.5, gamma_max=2.0), LinearSpring(k=3.0),
        ExponentialSpring(k=0.5, a=1.5, gamma_max=2.5)]
LAW_IDS = [law.describe() for law in LAWS]


# -- class attributes -------------------------------------------------------------------------------
@pytest.mark.parametrize("joint, kind, actuated, n_springs, symbol", [
    (Passive(), "passive", False, 0, ""),
    (SEA(), "sea", True, 1, "^"),
    (VIA(), "via", True, 2, "^2"),
])
def test_joint_attributes(joint, kind, actuated, n_springs, symbol):
    assert isinstance(joint, Joint)
    assert joint.kind == kind
    assert joint.actuated is actuated
    assert joint.n_springs == n_springs
    assert joint.symbol == symbol


def test_default_spring_is_the_paper_law():
    for joint in (SEA(), VIA()):
        assert joint.spring == paper_spring()
        assert joint.spring.torque_max == pytest.approx(math.pi**3, rel=1e-12)


def test_joints_are_frozen():
    with pytest.raises(AttributeError):
        SEA().spring = LinearSpring()


# -- torque and stiffness -----------------------------------------------------------------------------
@pytest.mark.parametrize("law", LAWS, ids=LAW_IDS)
def test_sea_torque_and_stiffness_are_the_springs(law):
    rng = np.random.default_rng(1)
    g = rng.uniform(-law.gamma_max, law.gamma_max, (7, 5))
    sea = SEA(law)
    np.testing.assert_array_equal(sea.torque(g), law.torque(g))
    np.testing.assert_array_equal(sea.stiffness(g), law.stiffness(g))
    assert sea.torque(g).shape == (7, 5)


def test_sea_paper_values():
    sea = SEA()
    g = np.array([0.0, 0.5, -1.0, math.pi])
    np.testing.assert_allclose(sea.torque(g), 5 * np.sin(g) + g**3, rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(sea.stiffness(g), 5 * np.cos(g) + 3 * g**2, rtol=1e-14, atol=1e-14)


@pytest.mark.parametrize("law", LAWS, ids=LAW_IDS)
def test_via_net_torque_and_stiffness(law):
    rng = np.random.default_rng(2)
    g1 = rng.uniform(-law.gamma_max, law.gamma_max, 200)
    g2 = rng.uniform(-law.gamma_max, law.gamma_max, 200)
    via = VIA(law)
    np.testing.assert_allclose(via.torque(g1, g2), law.torque(g1) - law.torque(g2), rtol=1e-14, atol=1e-12)
    np.testing.assert_allclose(via.stiffness(g1, g2), law.stiffness(g1) + law.stiffness(g2), rtol=1e-14)


def test_via_paper_values_and_cocontraction_at_zero_torque():
    via = VIA()
    g = np.linspace(-math.pi, math.pi, 13)
    # gamma_1 = gamma_2: zero net torque, twice one spring's stiffness
    np.testing.assert_allclose(via.torque(g, g), 0.0, atol=1e-13)
    np.testing.assert_allclose(via.stiffness(g, g), 2 * (5 * np.cos(g) + 3 * g**2), rtol=1e-14)
    assert via.stiffness(math.pi, math.pi) == pytest.approx(2 * (3 * math.pi**2 - 5), rel=1e-14)
    assert via.torque(1.0, -1.0) == pytest.approx(2 * (5 * math.sin(1.0) + 1.0), rel=1e-14)


# -- capacities ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("law", LAWS, ids=LAW_IDS)
def test_torque_capacity(law):
    smax = float(law.torque(law.gamma_max))
    assert Passive().torque_capacity() == 0.0
    assert SEA(law).torque_capacity() == pytest.approx(smax, rel=1e-14)
    assert VIA(law).torque_capacity() == pytest.approx(2 * smax, rel=1e-14)


def test_paper_torque_capacity():
    assert SEA().torque_capacity() == pytest.approx(math.pi**3, rel=1e-13)
    assert VIA().torque_capacity() == pytest.approx(2 * math.pi**3, rel=1e-13)


# -- VIA co-contraction ----------------------------------------------------------------------------------
@pytest.mark.parametrize("law", LAWS, ids=LAW_IDS)
def test_cocontraction_interval_ends_hold_the_torque(law):
    rng = np.random.default_rng(3)
    via = VIA(law)
    gmax, tmax = law.gamma_max, law.torque_max
    tau = rng.uniform(-2 * tmax, 2 * tmax, 500)
    tau[:3] = [0.0, 2 * tmax, -2 * tmax]
    lo, hi = via.cocontraction_interval(tau)
    assert lo.shape == hi.shape == tau.shape
    assert np.all(lo <= hi + 1e-12)
    tol = 1e-10 * gmax
    for g1 in (lo, hi, 0.5 * (lo + hi)):
        g2 = via.antagonist(tau, g1)
        np.testing.assert_allclose(via.torque(g1, g2), tau, rtol=1e-10, atol=1e-10 * tmax)
        assert np.all(np.abs(g1) <= gmax + tol)
        assert np.all(np.abs(g2) <= gmax + tol)


@pytest.mark.parametrize("law", LAWS, ids=LAW_IDS)
def test_cocontraction_interval_is_maximal(law):
    """Just outside ``[lo, hi]`` one of the two springs needs a deflection beyond gamma_max."""
    rng = np.random.default_rng(4)
    via = VIA(law)
    gmax, tmax = law.gamma_max, law.torque_max
    tau = rng.uniform(-1.9 * tmax, 1.9 * tmax, 500)
    lo, hi = via.cocontraction_interval(tau)
    eps = 1e-6 * gmax
    for g1 in (lo - eps, hi + eps):
        # the second spring must carry s(gamma_1) - tau; beyond tmax that needs |gamma_2| > gamma_max
        too_far_1 = np.abs(g1) > gmax
        too_far_2 = np.abs(law.torque(g1) - tau) > tmax
        assert np.all(too_far_1 | too_far_2)


def test_cocontraction_interval_values():
    via = VIA()
    tmax = via.spring.torque_max
    # zero torque: gamma_1 may run over the whole range, gamma_2 = gamma_1;
    # the full capacity leaves a single point, gamma_1 = gamma_max, gamma_2 = -gamma_max;
    # tau = tmax moves the interval up to [s^-1(tau - tmax), gamma_max] = [0, gamma_max]
    tau = np.array([0.0, 2 * tmax, -2 * tmax, tmax])
    lo, hi = via.cocontraction_interval(tau)
    np.testing.assert_allclose(lo, [-math.pi, math.pi, -math.pi, 0.0], atol=1e-9)
    np.testing.assert_allclose(hi, [math.pi, math.pi, -math.pi, math.pi], atol=1e-9)
    np.testing.assert_allclose(via.antagonist(tau[1:3], hi[1:3]), [-math.pi, math.pi], atol=1e-9)


def test_cocontraction_interval_and_antagonist_accept_scalars():
    # regression: UniformHermite worked in place on 0-d inputs, which NumPy turns into scalars (TypeError)
    via = VIA()
    lo, hi = via.cocontraction_interval(0.0)
    assert float(lo) == pytest.approx(-math.pi, abs=1e-12)
    assert float(hi) == pytest.approx(math.pi, abs=1e-12)
    assert float(via.antagonist(0.0, 0.5)) == pytest.approx(0.5, abs=1e-12)
    assert np.ndim(via.spring.inverse(1.0)) == 0 and np.shape(via.spring.inverse(np.ones((2, 3)))) == (2, 3)


@pytest.mark.parametrize("law", LAWS, ids=LAW_IDS)
def test_antagonist_round_trip(law):
    rng = np.random.default_rng(5)
    via = VIA(law)
    g1 = rng.uniform(-law.gamma_max, law.gamma_max, 1000)
    g2 = rng.uniform(-law.gamma_max, law.gamma_max, 1000)
    tau = via.torque(g1, g2)
    np.testing.assert_allclose(via.antagonist(tau, g1), g2, rtol=0, atol=1e-9 * law.gamma_max)
    # zero net torque: the springs co-contract, gamma_2 = gamma_1
    np.testing.assert_allclose(via.antagonist(np.zeros_like(g1), g1), g1, rtol=0, atol=1e-12 * law.gamma_max)


# -- joint_from_name --------------------------------------------------------------------------------------
def test_joint_kinds_table():
    assert JOINT_KINDS == {"passive": Passive, "sea": SEA, "via": VIA}


@pytest.mark.parametrize("name, cls", [("passive", Passive), ("sea", SEA), ("via", VIA),
                                       (" SEA ", SEA), ("Via", VIA), ("PASSIVE", Passive)])
def test_joint_from_name(name, cls):
    j = joint_from_name(name)
    assert type(j) is cls
    if cls is not Passive:
        assert j.spring == paper_spring()


@pytest.mark.parametrize("name", ["sea", "via"])
def test_joint_from_name_with_spring(name):
    law = CubicSpring(k1=1.0, k3=2.0, gamma_max=1.5)
    j = joint_from_name(name, law)
    assert j.spring is law
    assert j.torque_capacity() == pytest.approx(j.n_springs * law.torque_max)


@pytest.mark.parametrize("name", ["spring", "", "sea2", "elastic", "R"])
def test_joint_from_name_unknown(name):
    with pytest.raises(JointError) as info:
        joint_from_name(name)
    msg = str(info.value)
    assert repr(name) in msg
    for kind in ("passive", "sea", "via"):
        assert kind in msg
    assert isinstance(info.value, InputError) and isinstance(info.value, ValueError)


def test_passive_joint_takes_no_spring():
    with pytest.raises(JointError, match="passive"):
        joint_from_name("passive", paper_spring())


@pytest.mark.parametrize("cls", [SEA, VIA])
@pytest.mark.parametrize("bad", ["paper", 5.0, None, lambda g: g])
def test_actuated_joint_needs_a_spring_law(cls, bad):
    with pytest.raises(JointError, match=f"{cls.__name__} needs a SpringLaw"):
        cls(bad)


def test_joint_from_name_with_bad_spring():
    with pytest.raises(JointError, match="SpringLaw"):
        joint_from_name("via", "cubic")
