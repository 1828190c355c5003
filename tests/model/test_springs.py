"""Spring laws: inverse round trip, validation, the Hermite torque-stiffness table."""

import math

import numpy as np
import pytest

from vsmlab.errors import SpringLawError
from vsmlab.model import (CallableSpring, CubicSpring, ExponentialSpring, LinearSpring, SineCubicSpring,
                            paper_spring, spring_from_spec)

LAWS = [paper_spring(), LinearSpring(k=3.0), CubicSpring(k1=2.0, k3=0.5, gamma_max=2.0),
        ExponentialSpring(k=0.5, a=1.5, gamma_max=2.5), SineCubicSpring(a=2.0, b=0.3, gamma_max=1.5)]


def test_paper_law_values():
    s = paper_spring()
    assert s.gamma_max == math.pi
    assert s.torque_max == pytest.approx(math.pi**3, rel=1e-12)
    assert s.stiffness(0.0) == pytest.approx(5.0)
    assert s.stiffness(math.pi) == pytest.approx(3 * math.pi**2 - 5)
    assert s.is_stiffening


@pytest.mark.parametrize("law", LAWS, ids=lambda s: s.describe())
def test_inverse_round_trip(law):
    rng = np.random.default_rng(0)
    g = rng.uniform(-law.gamma_max, law.gamma_max, 10_000)
    np.testing.assert_allclose(law.inverse(law.torque(g)), g, rtol=0, atol=1e-12 * law.gamma_max)
    tau = rng.uniform(-law.torque_max, law.torque_max, 10_000)
    np.testing.assert_allclose(law.torque(law.inverse(tau)), tau, rtol=1e-12, atol=1e-12 * law.torque_max)


@pytest.mark.parametrize("law", LAWS, ids=lambda s: s.describe())
def test_derivatives_and_energy(law):
    g = np.linspace(-0.95, 0.95, 41) * law.gamma_max
    h = 1e-6 * law.gamma_max
    np.testing.assert_allclose(law.stiffness(g), (law.torque(g + h) - law.torque(g - h)) / (2 * h), rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(law.curvature(g), (law.stiffness(g + h) - law.stiffness(g - h)) / (2 * h),
                               rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(law.torque(g), (law.energy(g + h) - law.energy(g - h)) / (2 * h), rtol=1e-6, atol=1e-8)
    assert law.energy(0.0) == 0.0


@pytest.mark.parametrize("law", LAWS, ids=lambda s: s.describe())
def test_torque_stiffness_table_accuracy(law):
    table = law.torque_stiffness_table()
    tau = np.random.default_rng(1).uniform(-law.torque_max, law.torque_max, 50_000)
    k, dk = table(tau)
    exact = law.stiffness_at_torque(tau)
    np.testing.assert_allclose(k, exact, rtol=1e-10)
    g = law.inverse(tau)
    slope = law.curvature(g) / law.stiffness(g)
    np.testing.assert_allclose(dk, slope, rtol=0, atol=1e-6 * max(1.0, np.max(np.abs(slope))))


def test_inverse_rejects_torque_beyond_capacity():
    s = paper_spring()
    with pytest.raises(SpringLawError, match="exceeds the largest"):
        s.inverse([s.torque_max * 1.01])
    assert s.inverse([s.torque_max * 1.01], clip=True)[0] == pytest.approx(math.pi)


@pytest.mark.parametrize("torque, stiffness, match", [
    (lambda g: 5 * np.sin(g) * g**3, lambda g: 5 * np.cos(g) * g**3 + 15 * np.sin(g) * g**2, "not odd"),  # the misprint
    (lambda g: np.sin(g), lambda g: np.cos(g), "not positive"),  # turns over at pi/2
    (lambda g: g**3, lambda g: 3 * g**2, "not positive"),  # zero stiffness at 0
    (lambda g: g / (np.pi - np.abs(g)), lambda g: np.pi / (np.pi - np.abs(g)) ** 2, "not finite"),  # pole at pi
    (lambda g: 2 * g, lambda g: np.full_like(g, 3.0), "not the derivative"),
])
def test_invalid_laws_are_rejected(torque, stiffness, match):
    with pytest.raises(SpringLawError, match=match):
        CallableSpring(torque, stiffness, gamma_max=math.pi, name="bad")


@pytest.mark.parametrize("spec, match", [
    ({"kind": "helical"}, "unknown spring kind"),
    ({"kind": "linear", "k": -1.0}, "not positive"),
    ({"kind": "linear", "stiffness": 1.0}, "no parameter"),
    ({"kind": "linear", "k": "soft"}, "must be a number"),
    ({"kind": "linear", "gamma_max": 0.0}, "gamma_max"),
])
def test_spring_from_spec_errors(spec, match):
    with pytest.raises(SpringLawError, match=match):
        spring_from_spec(spec)


def test_spring_from_spec_builds_law():
    s = spring_from_spec({"kind": "cubic", "k1": 4, "k3": 2, "gamma_max": 1.0})
    assert isinstance(s, CubicSpring) and s.torque(1.0) == pytest.approx(6.0)


def test_linear_law_is_stiffening_but_flat():
    s = LinearSpring(k=2.0)
    assert s.is_stiffening
    np.testing.assert_allclose(s.stiffness_at_torque([-1.0, 0.0, 3.0]), 2.0)


def test_softening_law_is_not_stiffening():
    s = SineCubicSpring(a=5.0, b=0.02, gamma_max=1.2)  # s' = 5 cos g + 0.06 g^2 decreases
    assert not s.is_stiffening
