"""The paper's six designs (SPEC section 1): ids and order, their descriptions, the joints of every leg, the
paper's geometries and defaults, unknown ids, the spring of a design, and the symmetry of the base layout."""

import inspect
import json
import math

import numpy as np
import pytest

from vsmlab.errors import GeometryError, InputError, UnknownDesignError
from vsmlab.model import (DEFAULT_GEOMETRY, DEFAULT_RESOLUTION, DESIGN_IDS, DESIGNS, PAPER_GEOMETRIES, SEA, VIA,
                          CubicSpring, DesignInfo, Mechanism, Passive, design, design_info, paper_spring)

#: SPEC section 1, in the paper's row order: id -> (base, elbow) joint kinds per leg
PAPER_DESIGNS = {
    "R^2RR+R^RR": (("via", "passive"), ("sea", "passive")),
    "2R^2RR": (("via", "passive"), ("via", "passive")),
    "R^R^R+R^RR": (("sea", "sea"), ("sea", "passive")),
    "2R^R^R": (("sea", "sea"), ("sea", "sea")),
    "3R^RR": (("sea", "passive"),) * 3,
    "4R^RR": (("sea", "passive"),) * 4,
}
#: SPEC section 1: p (actuated coordinates) and the number of motors
PAPER_P = {"R^2RR+R^RR": (2, 3), "2R^2RR": (2, 4), "R^R^R+R^RR": (3, 3), "2R^R^R": (4, 4), "3R^RR": (3, 3),
           "4R^RR": (4, 4)}
KIND = {Passive: "passive", SEA: "sea", VIA: "via"}


@pytest.fixture
def designs_json(run_cli):
    """``vsmlab designs --format json``, run in-process."""
    status, out, err = run_cli("designs", "--format", "json")
    assert status == 0, err
    return json.loads(out)


# -- ids, order and descriptions ------------------------------------------------------------------------
def test_design_ids_in_paper_order():
    assert DESIGN_IDS == ("R^2RR+R^RR", "2R^2RR", "R^R^R+R^RR", "2R^R^R", "3R^RR", "4R^RR")
    assert DESIGN_IDS == tuple(PAPER_DESIGNS)


def test_designs_and_design_info_consistent():
    assert tuple(DESIGNS) == DESIGN_IDS
    for design_id in DESIGN_IDS:
        info = design_info(design_id)
        assert isinstance(info, DesignInfo)
        assert info is DESIGNS[design_id]
        assert info.id == design_id
        assert info.legs == PAPER_DESIGNS[design_id]
        assert info.n_legs == len(PAPER_DESIGNS[design_id])
        assert (info.p, info.n_motors) == PAPER_P[design_id]
        assert info.latex.startswith("$") and info.latex.endswith("$") and r"\hat{R}" in info.latex
    assert design_info("  3R^RR ") is DESIGNS["3R^RR"]


def test_design_groups():
    groups = {d: design_info(d).group for d in DESIGN_IDS}
    assert groups["R^2RR+R^RR"] == groups["2R^2RR"]
    assert groups["R^R^R+R^RR"] == groups["2R^R^R"]
    assert groups["3R^RR"] == groups["4R^RR"]
    assert len(set(groups.values())) == 3


def test_cli_designs_json_lists_the_designs_in_order(designs_json):
    assert [row["id"] for row in designs_json] == list(DESIGN_IDS)


@pytest.mark.parametrize("design_id", DESIGN_IDS)
def test_design_joints_per_leg(design_id, designs_json):
    row = {r["id"]: r for r in designs_json}[design_id]
    m = design(design_id)
    built = tuple((KIND[type(leg.base_joint)], KIND[type(leg.elbow_joint)]) for leg in m.legs)
    assert built == PAPER_DESIGNS[design_id]
    assert tuple((leg["base"], leg["elbow"]) for leg in row["legs"]) == built
    info = design_info(design_id)
    assert row["p"] == info.p == m.p
    assert row["motors"] == info.n_motors == m.n_motors
    assert row["solutions"] == 2**m.n_legs == len(m.solutions())
    assert row["group"] == info.group
    assert m.name == design_id and m.symbol == design_id


def test_cli_designs_text(run_cli):
    status, out, _ = run_cli("designs")
    assert status == 0
    lines = out.splitlines()
    assert [line.split()[0] for line in lines[1:]] == list(DESIGN_IDS)
    for line in lines[1:]:
        d = design_info(line.split()[0])
        assert line.split()[1:4] == [str(d.n_legs), str(d.p), str(d.n_motors)]


# -- geometry and defaults -------------------------------------------------------------------------------
def test_paper_geometries_and_defaults():
    assert PAPER_GEOMETRIES == {"A": (0.5, 0.25, 0.5), "B": (0.4, 0.4, 0.5)}
    assert DEFAULT_GEOMETRY == (0.5, 0.25, 0.5) == PAPER_GEOMETRIES["A"]
    assert DEFAULT_RESOLUTION == 201
    sig = inspect.signature(design).parameters
    assert (sig["r"].default, sig["l"].default, sig["e"].default) == DEFAULT_GEOMETRY


def test_default_resolution_is_the_workspace_default():
    from vsmlab.analysis import DEFAULT_RESOLUTION as analysis_default
    from vsmlab.analysis import grid_axes, workspace
    assert analysis_default == DEFAULT_RESOLUTION
    assert inspect.signature(workspace).parameters["resolution"].default == 201
    assert grid_axes(design("2R^R^R"))[0].size == 201


@pytest.mark.parametrize("design_id", DESIGN_IDS)
@pytest.mark.parametrize("geometry", ["A", "B"])
def test_design_geometry(design_id, geometry, paper_design):
    r, l, e = PAPER_GEOMETRIES[geometry]
    m = paper_design(design_id, geometry)
    assert isinstance(m, Mechanism)
    np.testing.assert_array_equal(m.r, r)
    np.testing.assert_array_equal(m.l, l)
    np.testing.assert_allclose(np.hypot(m.bases[:, 0], m.bases[:, 1]), e, rtol=1e-15)
    np.testing.assert_allclose(m.centroid, 0.0, atol=1e-15)
    assert m.half_width == pytest.approx(e + r + l, rel=1e-14)


def test_default_design_is_geometry_a():
    m = design("2R^R^R")
    np.testing.assert_array_equal(m.bases, [[-0.5, 0.0], [0.5, 0.0]])
    np.testing.assert_array_equal(m.r, 0.5)
    np.testing.assert_array_equal(m.l, 0.25)


def test_design_custom_geometry():
    m = design("3R^RR", r=0.7, l=0.3, e=1.5)
    np.testing.assert_array_equal(m.r, 0.7)
    np.testing.assert_array_equal(m.l, 0.3)
    np.testing.assert_allclose(m.bases[0], [0.0, 1.5], atol=1e-15)


@pytest.mark.parametrize("field", ["r", "l", "e"])
@pytest.mark.parametrize("bad", [0.0, -0.5, math.nan, math.inf])
def test_design_rejects_bad_lengths(field, bad):
    with pytest.raises(GeometryError, match=f"^{field}="):
        design("4R^RR", **{field: bad})


def test_design_with_disjoint_legs_is_built():
    """SPEC/design(): a geometry whose legs never meet is built (tables then have empty cells)."""
    m = design("2R^R^R", r=0.1, l=0.1, e=0.5)
    assert m.n_legs == 2 and m.p == 4


# -- unknown ids -----------------------------------------------------------------------------------------
@pytest.mark.parametrize("bad", ["5R^RR", "2RRR", "r^2rr+r^rr", "", "R^2RR + R^RR"])
@pytest.mark.parametrize("func", [design, design_info])
def test_unknown_design(func, bad):
    with pytest.raises(UnknownDesignError) as info:
        func(bad)
    msg = str(info.value)
    assert repr(bad) in msg
    assert "allowed: " + ", ".join(DESIGN_IDS) in msg
    assert not msg.startswith(("'", '"'))  # not KeyError's quoting
    assert isinstance(info.value, InputError)
    assert isinstance(info.value, KeyError) and isinstance(info.value, ValueError)


@pytest.mark.parametrize("typed, closest", [("4RRR", "4R^RR"), ("4r^rr", "4R^RR"), ("4R^ RR", "4R^RR"),
                                            ("4rhrr", "4R^RR"), ("2RRR", "2R^R^R"), ("r^2rr+r^rr", "R^2RR+R^RR"),
                                            ("R^2RR + R^RR", "R^2RR+R^RR"), ("3R^R", "3R^RR"),
                                            ("2R^2R", "2R^2RR")])
def test_a_near_miss_suggests_the_closest_id(typed, closest):
    with pytest.raises(UnknownDesignError) as info:
        design_info(typed)
    msg = str(info.value)
    assert msg.startswith(f"unknown design {typed!r} (did you mean {closest}?); allowed: ")
    assert "allowed: " + ", ".join(DESIGN_IDS) in msg and "\n" not in msg


@pytest.mark.parametrize("typed", ["nope", "", "xyzzy+foo"])
def test_nothing_close_suggests_nothing(typed):
    with pytest.raises(UnknownDesignError) as info:
        design_info(typed)
    assert "did you mean" not in str(info.value)


@pytest.mark.parametrize("design_id", DESIGN_IDS)
def test_the_file_name_spelling_is_an_alias(design_id, examples_dir):
    """``h`` for ``^``, as the files in examples/ are named: accepted (not just suggested), the canonical id kept."""
    alias = design_id.replace("^", "h")
    assert design_info(alias) is design_info(design_id) is design_info(f" {alias} ")
    assert design(alias).name == design_id
    assert (examples_dir / f"{alias}.toml").exists()


def test_design_ids_are_defined_once():
    """The ids, geometries and defaults come from vsmlab._constants (no NumPy), and the facades re-export them."""
    import vsmlab
    import vsmlab._constants as C
    import vsmlab.analysis as analysis
    import vsmlab.analysis._metrics as metrics
    assert DESIGN_IDS is C.DESIGN_IDS and tuple(DESIGNS) == C.DESIGN_IDS and vsmlab.DESIGN_IDS is C.DESIGN_IDS
    assert PAPER_GEOMETRIES is C.PAPER_GEOMETRIES and DEFAULT_GEOMETRY is C.DEFAULT_GEOMETRY
    assert DEFAULT_RESOLUTION is C.DEFAULT_RESOLUTION
    assert analysis.PRELOAD_SPACES is C.PRELOAD_SPACES and analysis.MAP_QUANTITIES is C.MAP_QUANTITIES
    assert metrics.MAP_QUANTITIES == C.MAP_QUANTITIES


# -- springs ----------------------------------------------------------------------------------------------
@pytest.mark.parametrize("design_id", DESIGN_IDS)
def test_design_spring_on_every_actuated_joint(design_id):
    law = CubicSpring(k1=3.0, k3=0.2, gamma_max=2.0)
    m = design(design_id, spring=law)
    assert len(m.actuated) == m.p
    for c in m.actuated:
        assert c.joint.spring is law
    for leg, kinds in zip(m.legs, PAPER_DESIGNS[design_id]):
        for joint, kind in zip(leg.joints, kinds):
            assert KIND[type(joint)] == kind
            assert joint.actuated == (kind != "passive")


@pytest.mark.parametrize("design_id", DESIGN_IDS)
def test_design_default_spring_is_the_papers(design_id):
    assert all(c.joint.spring == paper_spring() for c in design(design_id).actuated)


# -- symmetry of the base layout --------------------------------------------------------------------------
def _same_point_set(a, b, tol=1e-12):
    d = np.linalg.norm(a[:, None, :] - b[None, :, :], axis=-1)
    return bool(np.all(d.min(axis=1) < tol) and np.all(d.min(axis=0) < tol))


@pytest.mark.parametrize("design_id, n", [("3R^RR", 3), ("4R^RR", 4)])
@pytest.mark.parametrize("geometry", ["A", "B"])
def test_bases_are_rotation_symmetric(design_id, n, geometry, paper_design):
    m = paper_design(design_id, geometry)
    assert m.n_legs == n
    for k in range(1, n):
        rotated = m.transformed(rotation=2 * math.pi * k / n)
        assert _same_point_set(rotated.bases, m.bases)
        # leg i goes to the place of leg i + k (counter-clockwise order)
        np.testing.assert_allclose(rotated.bases, np.roll(m.bases, -k, axis=0), atol=1e-12)
    # and a rotation that is not a multiple of 2 pi / n does not map the set onto itself
    assert not _same_point_set(m.transformed(rotation=math.pi / n).bases, m.bases)


@pytest.mark.parametrize("design_id", ["R^2RR+R^RR", "2R^2RR", "R^R^R+R^RR", "2R^R^R"])
def test_two_leg_bases_are_point_symmetric(design_id):
    m = design(design_id)
    assert _same_point_set(m.transformed(rotation=math.pi).bases, m.bases)
    assert not _same_point_set(m.transformed(rotation=math.pi / 2).bases, m.bases)
