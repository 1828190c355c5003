"""Legs and mechanisms (SPEC sections 1 and 2): construction and validation, symmetric base layouts, the
kinematic solutions and their parsing, the actuated coordinates of the six designs, replacing springs."""

import math

import numpy as np
import pytest

from vsmlab.errors import GeometryError, InputError, JointError, SolutionError
from vsmlab.model import (DESIGN_IDS, SEA, VIA, ActuatedCoordinate, CubicSpring, Leg, LinearSpring, Mechanism,
                          Passive, design, paper_spring, parse_solution, solutions, symmetric_bases)


def two_sea_legs(**kw):
    return (Leg((-0.5, 0.0), 0.5, 0.25, SEA(), **kw), Leg((0.5, 0.0), 0.5, 0.25, SEA(), **kw))


# -- Leg -----------------------------------------------------------------------------------------------
def test_leg_defaults_and_normalisation():
    leg = Leg([1, 2], 1, 2)
    assert leg.base == (1.0, 2.0) and isinstance(leg.base, tuple)
    assert type(leg.r) is float and type(leg.l) is float
    assert isinstance(leg.base_joint, Passive) and isinstance(leg.elbow_joint, Passive)
    assert leg.joints == (leg.base_joint, leg.elbow_joint)
    assert leg.symbol == "RRR"
    assert Leg((0, 0), 1, 1, VIA(), Passive()).symbol == "R^2RR"
    assert Leg((0, 0), 1, 1, SEA(), SEA()).symbol == "R^R^R"


@pytest.mark.parametrize("field", ["r", "l"])
@pytest.mark.parametrize("bad", [0, 0.0, -1.0, -1e-300, math.nan, math.inf, -math.inf, "abc", None])
def test_leg_rejects_bad_lengths(field, bad):
    kw = {"r": 0.5, "l": 0.25, field: bad}
    with pytest.raises(GeometryError) as info:
        Leg((0.0, 0.0), kw["r"], kw["l"], SEA())
    msg = str(info.value)
    assert msg.startswith(f"{field}=")
    assert "positive finite" in msg
    assert isinstance(info.value, InputError) and isinstance(info.value, ValueError)


def test_leg_accepts_numeric_strings():
    assert Leg((0, 0), "0.5", "0.25").r == 0.5


@pytest.mark.parametrize("base", [(0.0,), (0.0, 1.0, 2.0), (math.nan, 0.0), (0.0, math.inf), "xy", 3.0, None])
def test_leg_rejects_bad_bases(base):
    with pytest.raises(GeometryError, match="leg base"):
        Leg(base, 0.5, 0.25)


@pytest.mark.parametrize("field", ["base_joint", "elbow_joint"])
def test_leg_rejects_non_joints(field):
    with pytest.raises(JointError, match=field):
        Leg((0, 0), 0.5, 0.25, **{field: "sea"})


# -- Mechanism ------------------------------------------------------------------------------------------
def test_mechanism_basic_properties():
    legs = (Leg((1.0, 0.0), 0.5, 0.3, SEA()), Leg((3.0, 0.0), 0.6, 0.4, Passive(), SEA()),
            Leg((2.0, 2.0), 0.7, 0.2, VIA()))
    m = Mechanism(list(legs), name="trio")
    assert m.legs == legs and isinstance(m.legs, tuple)
    assert m.name == "trio"
    assert m.n_legs == 3
    np.testing.assert_array_equal(m.bases, [[1, 0], [3, 0], [2, 2]])
    np.testing.assert_array_equal(m.r, [0.5, 0.6, 0.7])
    np.testing.assert_array_equal(m.l, [0.3, 0.4, 0.2])
    np.testing.assert_allclose(m.centroid, [2.0, 2.0 / 3.0])
    c = np.array([2.0, 2.0 / 3.0])
    expected_h = max(np.hypot(*(np.array(b) - c)) + r + l for b, r, l in
                     [((1, 0), 0.5, 0.3), ((3, 0), 0.6, 0.4), ((2, 2), 0.7, 0.2)])
    assert m.half_width == pytest.approx(expected_h, rel=1e-14)
    assert [c.label for c in m.actuated] == ["leg1.base", "leg2.elbow", "leg3.base"]
    assert m.p == 3 and m.null_dim == 1 and m.n_motors == 4 and m.has_via
    assert m.spring_labels == ("leg1.base", "leg2.elbow", "leg3.base.1", "leg3.base.2")
    assert m.symbol == "R^RR+RR^R+R^2RR"
    assert Mechanism(two_sea_legs()).name == "custom"


def test_actuated_coordinates():
    m = Mechanism((Leg((-1, 0), 1, 1, SEA(), SEA()), Leg((1, 0), 1, 1, Passive(), VIA())))
    assert m.actuated == (ActuatedCoordinate(0, 0, m.legs[0].base_joint),
                          ActuatedCoordinate(0, 1, m.legs[0].elbow_joint),
                          ActuatedCoordinate(1, 1, m.legs[1].elbow_joint))
    assert [c.label for c in m.actuated] == ["leg1.base", "leg1.elbow", "leg2.elbow"]
    assert m.spring_labels == ("leg1.base", "leg1.elbow", "leg2.elbow.1", "leg2.elbow.2")


def test_mechanism_needs_two_legs():
    with pytest.raises(GeometryError, match="at least 2 legs, got 1"):
        Mechanism((Leg((0, 0), 1, 1, SEA(), SEA()),))
    with pytest.raises(GeometryError, match="at least 2 legs, got 0"):
        Mechanism(())


def test_mechanism_rejects_non_legs():
    with pytest.raises(GeometryError, match="must be a Leg"):
        Mechanism((two_sea_legs()[0], ((0.5, 0.0), 0.5, 0.25)))


def test_mechanism_rejects_coincident_bases():
    legs = (Leg((0.5, 0.0), 0.5, 0.25, SEA()), Leg((-0.5, 0.0), 0.5, 0.25, SEA()),
            Leg((0.5, 1e-14), 0.4, 0.4, SEA()))
    with pytest.raises(GeometryError, match=r"legs 1 and 3 have the same base"):
        Mechanism(legs)


@pytest.mark.parametrize("joints", [((Passive(), Passive()), (Passive(), Passive())),
                                    ((SEA(), Passive()), (Passive(), Passive()))])
def test_mechanism_needs_two_actuated_joints(joints):
    legs = tuple(Leg(b, 0.5, 0.25, *j) for b, j in zip([(-0.5, 0.0), (0.5, 0.0)], joints))
    with pytest.raises(JointError, match="needs at least 2"):
        Mechanism(legs, name="weak")


def test_one_via_counts_once_in_p():
    m = Mechanism((Leg((-0.5, 0.0), 0.5, 0.25, VIA()), Leg((0.5, 0.0), 0.5, 0.25, SEA())))
    assert m.p == 2 and m.n_motors == 3


def test_mechanism_is_frozen():
    m = Mechanism(two_sea_legs())
    with pytest.raises(AttributeError):
        m.name = "other"


# -- symmetric bases ----------------------------------------------------------------------------------
@pytest.mark.parametrize("e", [0.5, 1.0, 2.3])
def test_symmetric_bases_two_legs(e):
    """SPEC: for n = 2, a_1 = pi: leg 1 at (-e, 0), leg 2 at (e, 0)."""
    np.testing.assert_array_equal(symmetric_bases(2, e), [[-e, 0.0], [e, 0.0]])


@pytest.mark.parametrize("n", [3, 4])
@pytest.mark.parametrize("e", [0.5, 1.7])
def test_symmetric_bases_three_and_four_legs(n, e):
    """SPEC: a_i = pi/2 + 2 pi (i - 1) / n, counter-clockwise, radius e."""
    b = symmetric_bases(n, e)
    assert b.shape == (n, 2)
    a = math.pi / 2 + 2 * math.pi * np.arange(n) / n
    np.testing.assert_allclose(b, e * np.stack([np.cos(a), np.sin(a)], axis=-1), rtol=0, atol=1e-15 * e)
    np.testing.assert_allclose(np.hypot(b[:, 0], b[:, 1]), e, rtol=1e-15)
    assert tuple(b[0]) == (0.0, e)  # leg 1 on top, exact zero
    # counter-clockwise: the angle of leg i+1 is 2 pi / n ahead of leg i
    ang = np.unwrap(np.arctan2(b[:, 1], b[:, 0]))
    np.testing.assert_allclose(np.diff(ang), 2 * math.pi / n, rtol=1e-12)


def test_symmetric_bases_four_legs_exact():
    np.testing.assert_array_equal(symmetric_bases(4, 0.5), [[0, 0.5], [-0.5, 0], [0, -0.5], [0.5, 0]])


def test_symmetric_bases_first_angle_and_more_legs():
    b = symmetric_bases(5, 1.0)  # default a_1 = pi/2 for every n > 2
    np.testing.assert_allclose(b[0], [0.0, 1.0], atol=1e-15)
    b = symmetric_bases(2, 1.0, first_angle=math.pi / 2)
    np.testing.assert_allclose(b, [[0, 1], [0, -1]], atol=1e-15)


@pytest.mark.parametrize("n", [1, 0, -2, 2.5])
def test_symmetric_bases_rejects_bad_n(n):
    with pytest.raises(GeometryError, match="n="):
        symmetric_bases(n, 0.5)


@pytest.mark.parametrize("e", [0.0, -0.5, math.nan, math.inf])
def test_symmetric_bases_rejects_bad_radius(e):
    with pytest.raises(GeometryError, match=r"^e="):
        symmetric_bases(3, e)


# -- kinematic solutions ------------------------------------------------------------------------------
def test_solutions_two_legs_paper_order():
    assert solutions(2) == [(1, 1), (2, 1), (1, 2), (2, 2)]


@pytest.mark.parametrize("n", [2, 3, 4, 5])
def test_solutions_enumeration(n):
    sols = solutions(n)
    assert len(sols) == 2**n == len(set(sols))
    assert all(isinstance(s, tuple) and len(s) == n and set(s) <= {1, 2} for s in sols)
    # leg 1 varies fastest: solution k is k in binary, least significant bit first, plus one
    for k, s in enumerate(sols):
        assert s == tuple(1 + (k >> i) % 2 for i in range(n))
    assert sols[0] == (1,) * n and sols[-1] == (2,) * n
    assert sols[1] == (2,) + (1,) * (n - 1)


def test_mechanism_solutions():
    assert design("3R^RR").solutions() == solutions(3)
    assert design("3R^RR").solutions()[:3] == [(1, 1, 1), (2, 1, 1), (1, 2, 1)]


@pytest.mark.parametrize("sol", [(1, 2, 1), [1, 2, 1], "1,2,1", " 1, 2 ,1 ", "1 2 1", np.array([1, 2, 1]),
                                 (1.0, 2.0, 1.0), ("1", "2", "1"), (np.int64(1), np.int64(2), np.int64(1))])
def test_parse_solution_accepts(sol):
    out = parse_solution(sol, 3)
    assert out == (1, 2, 1)
    assert all(type(v) is int for v in out)


@pytest.mark.parametrize("sol", ["1-2-1", "121", "[1, 2, 1]", "[1,2,1]", " [1, 2, 1] ", "(1, 2, 1)", " 1-2-1 ",
                                 "1 - 2 - 1", "[ 1-2-1 ]", "1,2-1"])
def test_parse_solution_reads_every_form_vsmlab_writes(sol):
    """Dashed (the canonical form), compact, bracketed lists, with blanks: pasting any output back works."""
    assert parse_solution(sol, 3) == (1, 2, 1)


@pytest.mark.parametrize("sol, said", [("1-2-3", "entry '3' must be 1 or 2"), ("123", "entry '3' must be 1 or 2"),
                                       ("1--2-1", "has an empty entry"), ("1,2,1,", "has an empty entry"),
                                       ("[1,2,1", "entry '[1' must be 1 or 2"), ("1;2;1", "entry '1;2;1'"),
                                       ("12 1", "entry '12' must be 1 or 2")])
def test_bad_solution_text_says_what_is_allowed(sol, said):
    with pytest.raises(SolutionError) as info:
        parse_solution(sol, 3)
    msg = str(info.value)
    assert said in msg and "\n" not in msg
    assert msg.endswith("write a solution as 1-2-1 (also 1,2,1, 121, [1, 2, 1] or 1 2 1)")


@pytest.mark.parametrize("sol", [(1, 2), (1, 2, 1, 1), "1,2", "", (), "1,2,1,2", "1-2", "1212", "[1, 2]"])
def test_parse_solution_rejects_wrong_length(sol):
    with pytest.raises(SolutionError, match="3 legs") as info:
        parse_solution(sol, 3)
    assert isinstance(info.value, InputError)


@pytest.mark.parametrize("sol", [(1, 3, 1), (0, 1, 2), (1, 2, -1), (1, 1.5, 2), "1,x,2", (1, None, 2),
                                 (True, 2, 1), (1, 2, np.bool_(True)), "1,2,3"])
def test_parse_solution_rejects_bad_entries(sol):
    with pytest.raises(SolutionError, match="must be 1 or 2"):
        parse_solution(sol, 3)


@pytest.mark.parametrize("sol", [None, 12, 1.0])
def test_parse_solution_rejects_non_sequences(sol):
    with pytest.raises(SolutionError, match="sequence"):
        parse_solution(sol, 2)


# -- the six designs -----------------------------------------------------------------------------------
#: id -> (n_legs, actuated coordinate labels, spring labels, n_motors): the table of SPEC section 1
DESIGN_TABLE = {
    "R^2RR+R^RR": (2, ("leg1.base", "leg2.base"), ("leg1.base.1", "leg1.base.2", "leg2.base"), 3),
    "2R^2RR": (2, ("leg1.base", "leg2.base"), ("leg1.base.1", "leg1.base.2", "leg2.base.1", "leg2.base.2"), 4),
    "R^R^R+R^RR": (2, ("leg1.base", "leg1.elbow", "leg2.base"), ("leg1.base", "leg1.elbow", "leg2.base"), 3),
    "2R^R^R": (2, ("leg1.base", "leg1.elbow", "leg2.base", "leg2.elbow"),
               ("leg1.base", "leg1.elbow", "leg2.base", "leg2.elbow"), 4),
    "3R^RR": (3, ("leg1.base", "leg2.base", "leg3.base"), ("leg1.base", "leg2.base", "leg3.base"), 3),
    "4R^RR": (4, ("leg1.base", "leg2.base", "leg3.base", "leg4.base"),
              ("leg1.base", "leg2.base", "leg3.base", "leg4.base"), 4),
}


def test_design_table_covers_every_design():
    assert set(DESIGN_TABLE) == set(DESIGN_IDS)


@pytest.mark.parametrize("design_id", list(DESIGN_TABLE))
def test_design_mechanism_properties(design_id, paper_design):
    n_legs, labels, springs, motors = DESIGN_TABLE[design_id]
    m = paper_design(design_id)
    assert m.name == design_id
    assert m.symbol == design_id
    assert m.n_legs == n_legs
    assert tuple(c.label for c in m.actuated) == labels
    assert m.p == len(labels)
    assert m.null_dim == len(labels) - 2
    assert m.spring_labels == springs
    assert m.n_motors == motors == len(springs)
    assert m.has_via == ("^2" in design_id)
    assert all(c.joint is m.legs[c.leg].joints[c.joint_index] for c in m.actuated)
    assert len(m.solutions()) == 2**n_legs


@pytest.mark.parametrize("design_id", list(DESIGN_TABLE))
def test_design_properties_agree_with_cli(design_id, paper_design, run_cli):
    import json
    status, out, _ = run_cli("designs", "--format", "json")
    assert status == 0
    row = {d["id"]: d for d in json.loads(out)}[design_id]
    m = paper_design(design_id)
    assert row["p"] == m.p
    assert row["motors"] == m.n_motors
    assert row["solutions"] == len(m.solutions())
    assert [(leg["base"], leg["elbow"]) for leg in row["legs"]] == [
        (leg.base_joint.kind, leg.elbow_joint.kind) for leg in m.legs]


# -- replace_springs --------------------------------------------------------------------------------------
@pytest.mark.parametrize("design_id", DESIGN_IDS)
def test_replace_springs(design_id):
    m = design(design_id)
    law = CubicSpring(k1=2.0, k3=0.5, gamma_max=2.0)
    m2 = m.replace_springs(law)
    assert isinstance(m2, Mechanism) and m2 is not m
    assert m2.name == m.name and m2.symbol == m.symbol
    np.testing.assert_array_equal(m2.bases, m.bases)
    np.testing.assert_array_equal(m2.r, m.r)
    np.testing.assert_array_equal(m2.l, m.l)
    assert m2.spring_labels == m.spring_labels
    for old, new in zip(m.legs, m2.legs):
        for jo, jn in zip(old.joints, new.joints):
            assert type(jn) is type(jo)
            if jo.actuated:
                assert jn.spring is law
                assert jo.spring == paper_spring()  # the original is untouched
            else:
                assert isinstance(jn, Passive)
    # and back again
    m3 = m2.replace_springs(LinearSpring(k=2.0))
    assert all(c.joint.spring == LinearSpring(k=2.0) for c in m3.actuated)


def test_replace_springs_rejects_non_laws():
    with pytest.raises(JointError, match="SpringLaw"):
        design("3R^RR").replace_springs("linear")
