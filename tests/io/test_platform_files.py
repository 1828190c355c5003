"""Mechanism files with a platform (issue 15): ``platform = {radius = a}`` or explicit points, the three examples."""

import tomllib
from pathlib import Path

import numpy as np
import pytest

import vsmlab
from vsmlab.errors import FileFormatError
from vsmlab.io import load_mechanism, mechanism_from_dict, mechanism_to_toml
from vsmlab.model import Platform

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

LEGS = """
spring = "paper"
[springs.paper]
kind = "sine-cubic"
[[legs]]
base = [0.0, 0.5]
r = 0.4
l = 0.4
base_joint = "sea"
elbow_joint = "passive"
[[legs]]
base = [-0.433, -0.25]
r = 0.4
l = 0.4
base_joint = "sea"
elbow_joint = "passive"
[[legs]]
base = [0.433, -0.25]
r = 0.4
l = 0.4
base_joint = "sea"
elbow_joint = "passive"
"""


@pytest.mark.parametrize("name, p, d", [("3RhRR-platform", 3, 0), ("4RhRR-platform", 4, 1),
                                        ("3RhRhR-platform", 6, 3)])
def test_the_platform_examples(name, p, d, tmp_path):
    mech = load_mechanism(EXAMPLES / f"{name}.toml")
    assert mech.dof == 3 and mech.p == p and mech.null_dim == d
    # they face their bases, and write back as platform = {radius = a}, equal
    assert mech.platform.is_radial(mech.bases)
    text = mechanism_to_toml(mech)
    assert "platform = {radius = " in text
    out = tmp_path / "again.toml"
    vsmlab.dump_mechanism(mech, out)
    assert load_mechanism(out) == mech


def test_the_4rrr_example_is_the_design_with_a_platform():
    mech = load_mechanism(EXAMPLES / "4RhRR-platform.toml")
    ref = vsmlab.design("4R^RR", r=0.4, l=0.4, platform=0.15)
    assert mech.legs == ref.legs and mech.platform == ref.platform


def test_explicit_points_and_characteristic_length_round_trip(tmp_path):
    text = "platform = {points = [[0.0, 0.1], [-0.05, -0.05], [0.05, -0.05]], characteristic_length = 0.2}\n" + LEGS
    mech = mechanism_from_dict(tomllib.loads(text), source="tri.toml")
    assert mech.platform == Platform(((0.0, 0.1), (-0.05, -0.05), (0.05, -0.05)), 0.2)
    out = tmp_path / "tri.toml"
    vsmlab.dump_mechanism(mech, out)
    assert "points = " in out.read_text() and "characteristic_length = 0.2" in out.read_text()
    assert load_mechanism(out) == mech


def test_radius_form_faces_the_bases():
    mech = mechanism_from_dict(tomllib.loads("platform = {radius = 0.1}\n" + LEGS), source="tri.toml")
    np.testing.assert_allclose(mech.platform.points / 0.1, mech.bases / np.linalg.norm(mech.bases, axis=1)[:, None],
                               atol=1e-3)


@pytest.mark.parametrize("platform, match", [
    ("platform = 0.1", "expected a table"),
    ("platform = {radius = 0.1, points = [[0, 0], [1, 0], [0, 1]]}", "either radius"),
    ("platform = {}", "either radius"),
    ("platform = {radius = -0.1}", "positive"),
    ("platform = {radius = 0.1, size = 2}", "unknown key"),
    ("platform = {points = [[0.0, 0.1], [0.1, 0.0]]}", "3 points"),
    ("platform = {points = [[0.0, 0.1], [0.1], [0.1, 0.0]]}", "two numbers"),
    ("platform = {points = [[0.1, 0.1], [0.1, 0.1], [0.1, 0.1]]}", "coincide"),
    ("platform = {radius = 0.1, characteristic_length = 0}", "positive"),
])
def test_bad_platform_tables(platform, match):
    with pytest.raises(FileFormatError, match=match) as info:
        mechanism_from_dict(tomllib.loads(platform + "\n" + LEGS), source="bad.toml")
    assert str(info.value).startswith("bad.toml: ") and "\n" not in str(info.value)


def test_a_file_with_too_few_actuated_joints_for_a_platform():
    legs = LEGS.replace('base_joint = "sea"', 'base_joint = "passive"', 1)
    with pytest.raises(FileFormatError, match="needs at least 3"):
        mechanism_from_dict(tomllib.loads("platform = {radius = 0.1}\n" + legs), source="two.toml")
