"""Platforms on mechanisms and designs (issue 15, SPEC section 12): the attachment convention, validation, and
what transformations keep."""

import math

import numpy as np
import pytest

from vsmlab.errors import GeometryError, JointError
from vsmlab.model import (DESIGN_IDS, SEA, Leg, Mechanism, Platform, design, radial_attachments,
                          scaled_mechanism, symmetric_bases)


@pytest.mark.parametrize("design_id, angles", [
    ("R^R^R+R^RR", (180, 0)), ("2R^R^R", (180, 0)),
    ("3R^RR", (90, 210, 330)), ("4R^RR", (90, 180, 270, 0)),
])
def test_alpha_i_is_the_angle_of_base_i(design_id, angles):
    mech = design(design_id, platform=0.15)
    p = mech.platform.points
    want = 0.15 * np.stack([np.cos(np.radians(angles)), np.sin(np.radians(angles))], axis=-1)
    np.testing.assert_allclose(p, want, atol=1e-15)
    # each attachment point faces its base
    np.testing.assert_allclose(p / 0.15, mech.bases / 0.5, atol=1e-15)
    assert mech.dof == 3 and mech.null_dim == mech.p - 3
    assert mech.platform_radius == 0.15 and mech.characteristic_length == 0.15


@pytest.mark.parametrize("design_id", ["R^2RR+R^RR", "2R^2RR"])
def test_designs_with_two_actuated_coordinates_cannot_hold_a_platform(design_id):
    with pytest.raises(JointError, match="cannot hold a platform") as info:
        design(design_id, platform=0.1)
    assert "\n" not in str(info.value)
    assert design(design_id, platform=0).platform is None  # 0 is the point end-effector


def test_platform_zero_is_the_point_end_effector():
    for d in DESIGN_IDS:
        assert design(d, platform=0.0) == design(d)
        assert design(d).dof == 2 and design(d).platform_radius == 0.0


@pytest.mark.parametrize("bad", [-0.1, math.nan, math.inf, "big", True])
def test_bad_platform_radius(bad):
    with pytest.raises(GeometryError, match="platform"):
        design("4R^RR", platform=bad)


def test_characteristic_length():
    mech = design("3R^RR", platform=0.1, characteristic_length=0.3)
    assert mech.characteristic_length == 0.3 and mech.platform_radius == 0.1
    with pytest.raises(GeometryError, match="characteristic length"):
        design("3R^RR", platform=0.1, characteristic_length=-1)
    with pytest.raises(GeometryError, match="platform only"):
        design("3R^RR", characteristic_length=0.3)


def test_explicit_attachments_and_their_checks():
    legs = tuple(Leg(tuple(b), 0.5, 0.5, SEA()) for b in symmetric_bases(3, 0.5))
    plat = Platform(((0.0, 0.1), (-0.05, -0.05), (0.05, -0.05)))
    mech = Mechanism(legs, "tri", plat)
    assert mech.platform.radius == pytest.approx(0.1) and not plat.is_radial(mech.bases)
    assert Platform.radial(mech.bases, 0.1).is_radial(mech.bases)
    with pytest.raises(GeometryError, match="attachment points for 3 legs"):
        Mechanism(legs, "tri", Platform(((0.0, 0.1), (0.1, 0.0))))
    with pytest.raises(GeometryError, match="coincide"):
        Platform(((0.1, 0.1), (0.1, 0.1), (0.1, 0.1)))
    with pytest.raises(GeometryError, match="two numbers"):
        Platform(((0.1,), (0.1, 0.0)))
    with pytest.raises(GeometryError, match="centroid"):
        radial_attachments([[0.0, 0.0], [1.0, 0.0], [-1.0, 0.0]], 0.1)


def test_a_platform_needs_three_actuated_coordinates():
    legs = (Leg((-0.5, 0.0), 0.5, 0.5, SEA()), Leg((0.5, 0.0), 0.5, 0.5, SEA()))
    with pytest.raises(JointError, match="needs at least 3"):
        Mechanism(legs, "pair", 0.1)


def test_transformations_keep_the_platform():
    mech = design("4R^RR", platform=0.1)
    assert mech.transformed(0.3).platform == mech.platform
    mirrored = mech.transformed(0.0, mirror=True).platform.points
    np.testing.assert_array_equal(mirrored, mech.platform.points * [1, -1])
    assert mech.replace_springs(mech.actuated[0].joint.spring).platform == mech.platform
    assert scaled_mechanism(mech, 1.1, 0.9, 1.2).platform == mech.platform
    # the workspace square holds the platform centre: h grows by the radius
    assert mech.half_width == pytest.approx(design("4R^RR").half_width + 0.1)
