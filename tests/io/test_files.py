"""Mechanism files (TOML) and measured springs (CSV): round trips, accuracy and clear errors."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from vsmlab.cli import main
from vsmlab.model import DESIGN_IDS, design
from vsmlab.errors import FileFormatError, SpringLawError
from vsmlab.io import (dump_mechanism, load_mechanism, load_spring_csv, mechanism_to_toml, read_spring_csv,
                          write_spring_csv)
from vsmlab.model import SEA, VIA, Passive
from vsmlab.analysis import configure
from vsmlab.model import Leg, Mechanism
from vsmlab.analysis import wssm
from vsmlab.analysis import stiffness_range
from vsmlab.model import (CallableSpring, CubicSpring, ExponentialSpring, MeasuredSpring, SpringLaw,
                            paper_spring, spring_from_spec)

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
RES = 31


def example_path(design_id: str) -> Path:
    """examples/ file of a paper design: the id with ``^`` (hat) spelled ``h``."""
    return EXAMPLES / (design_id.replace("^", "h") + ".toml")


def sampled_csv(path: Path, n: int, two_sided: bool = False) -> Path:
    """A CSV of the paper's law written independently of vsmlab's writer."""
    g = np.linspace(-math.pi if two_sided else 0.0, math.pi, n)
    t = 5.0 * np.sin(g) + g**3
    if two_sided:
        t = np.where(g < 0, -(5.0 * np.sin(-g) + (-g) ** 3), t)  # exactly odd samples
    np.savetxt(path, np.column_stack([g, t]), delimiter=",", header="deflection,torque", comments="")
    return path


# --------------------------------------------------------------------------------------------------
# round trips
# --------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("design_id", DESIGN_IDS)
def test_example_of_each_paper_design_gives_the_builtin_wssm(design_id):
    mech = load_mechanism(example_path(design_id))
    ref = design(design_id)
    assert mech == ref
    assert mech.symbol == design_id and mech.name == design_id
    for sol in ref.solutions():
        a = wssm(mech, sol, resolution=RES)
        b = wssm(ref, sol, resolution=RES)
        assert a.points == b.points and a.points > 0
        assert a.wssm == pytest.approx(b.wssm, rel=0, abs=1e-12)


def _random_mechanism(rng, n_legs: int) -> Mechanism:
    laws = [paper_spring(), CubicSpring(k1=float(rng.uniform(1, 5)), k3=float(rng.uniform(0.1, 2)), gamma_max=2.5),
            ExponentialSpring(k=float(rng.uniform(0.5, 2)), a=float(rng.uniform(0.5, 1.5)))]
    g = np.linspace(0, 2.0, 11)
    laws.append(MeasuredSpring(g, 3 * g + g**3))  # in-memory samples: written inline
    kinds = [Passive, SEA, VIA]
    legs = []
    angles = np.sort(rng.uniform(0, 2 * math.pi, n_legs))
    for i, a in enumerate(angles):
        base_kind = kinds[1 + (i % 2)] if i < 2 else kinds[int(rng.integers(0, 3))]
        elbow_kind = kinds[int(rng.integers(0, 2))]
        joint = lambda k: k() if k is Passive else k(laws[int(rng.integers(0, len(laws)))])  # noqa: E731
        legs.append(Leg((float(0.6 * math.cos(a)), float(0.6 * math.sin(a))), float(rng.uniform(0.3, 0.7)),
                        float(rng.uniform(0.2, 0.6)), joint(base_kind), joint(elbow_kind)))
    return Mechanism(tuple(legs), name=f"random {n_legs}-leg")


@pytest.mark.parametrize("n_legs", [2, 3, 4])
def test_dump_then_load_gives_an_equal_mechanism(tmp_path, n_legs):
    rng = np.random.default_rng(0)
    for k in range(3):
        mech = _random_mechanism(rng, n_legs)
        path = tmp_path / f"m{k}.toml"
        dump_mechanism(mech, path, description="round trip")
        back = load_mechanism(path)
        assert back == mech
        assert [c.joint.spring for c in back.actuated] == [c.joint.spring for c in mech.actuated]


def test_measured_spring_from_a_csv_is_written_as_a_relative_path(tmp_path):
    csv_path = sampled_csv(tmp_path / "law.csv", 101)
    mech = design("3R^RR", spring=load_spring_csv(csv_path))
    sub = tmp_path / "sub"
    sub.mkdir()
    dump_mechanism(mech, sub / "m.toml")
    text = (sub / "m.toml").read_text()
    assert 'csv = "../law.csv"' in text
    assert load_mechanism(sub / "m.toml") == mech


def test_callable_spring_cannot_be_written():
    law = CallableSpring(torque_fn=lambda g: 2 * g, stiffness_fn=lambda g: np.full_like(g, 2.0), name="two")
    with pytest.raises(FileFormatError, match="only built-in laws"):
        mechanism_to_toml(design("3R^RR", spring=law))


def test_top_level_default_spring_and_inline_tables(tmp_path):
    (tmp_path / "m.toml").write_text(
        'spring = {kind = "cubic", k1 = 4.0, k3 = 0.5}\n'
        '[[legs]]\nbase = [-0.5, 0]\nr = 0.5\nl = 0.25\nbase_joint = "sea"\nelbow_joint = "passive"\n'
        '[[legs]]\nbase = [0.5, 0]\nr = 0.5\nl = 0.25\nbase_joint = "via"\nelbow_joint = "passive"\n'
        'base_spring = {kind = "linear", k = 3.0}\n')
    mech = load_mechanism(tmp_path / "m.toml")
    assert mech.name == "m"
    assert mech.legs[0].base_joint.spring == CubicSpring(k1=4.0, k3=0.5)
    assert isinstance(mech.legs[1].base_joint, VIA) and mech.legs[1].base_joint.spring.kind == "linear"


# --------------------------------------------------------------------------------------------------
# measured springs
# --------------------------------------------------------------------------------------------------
def test_measured_spring_is_a_validated_spring_law(tmp_path):
    law = load_spring_csv(sampled_csv(tmp_path / "law.csv", 201))
    assert isinstance(law, SpringLaw) and law.odd_extended and law.is_stiffening
    assert law.gamma_max == pytest.approx(math.pi, abs=1e-15)
    assert law.torque_max == pytest.approx(math.pi**3, rel=1e-14)
    rng = np.random.default_rng(0)
    g = rng.uniform(-math.pi, math.pi, 500)
    ref = paper_spring()
    np.testing.assert_array_equal(law.torque(-g), -law.torque(g))  # exactly odd
    np.testing.assert_allclose(law.torque(g), ref.torque(g), rtol=1e-5, atol=1e-7)
    np.testing.assert_allclose(law.stiffness(g), ref.stiffness(g), rtol=1e-4)
    np.testing.assert_allclose(law.energy(g), ref.energy(g), rtol=1e-5, atol=1e-9)
    tau = rng.uniform(-law.torque_max, law.torque_max, 200)
    np.testing.assert_allclose(law.torque(law.inverse(tau)), tau, rtol=1e-10, atol=1e-10)
    # the stiffness is the PCHIP's derivative, the curvature its second derivative
    h = 1e-6
    np.testing.assert_allclose((law.torque(g + h) - law.torque(g - h)) / (2 * h), law.stiffness(g), rtol=1e-6)


def test_example_csv_is_the_paper_law():
    law = load_spring_csv(EXAMPLES / "paper_spring.csv")
    g = np.linspace(0, math.pi, 7)
    np.testing.assert_allclose(law.torque(g), paper_spring().torque(g), rtol=1e-6, atol=1e-9)


@pytest.mark.parametrize("design_id", DESIGN_IDS)
def test_measured_paper_law_gives_the_paper_results_within_1e_3(tmp_path, design_id):
    law = load_spring_csv(sampled_csv(tmp_path / "law.csv", 201))
    ref_mech = design(design_id)
    mech = design(design_id, spring=law)
    for sol in ref_mech.solutions()[:2]:
        a = wssm(mech, sol, resolution=RES)
        b = wssm(ref_mech, sol, resolution=RES)
        assert a.points == b.points and a.points > 0
        assert abs(a.wssm - b.wssm) < 1e-3
        assert a.range.method == b.range.method == "exact"
        # and pose by pose: the min and max ln det K_x themselves
        np.testing.assert_allclose(a.range.minimum.lndet, b.range.minimum.lndet, rtol=0, atol=1e-3)
        np.testing.assert_allclose(a.range.maximum.lndet, b.range.maximum.lndet, rtol=0, atol=1e-3)


def test_two_sided_samples_give_the_one_sided_result(tmp_path):
    one = load_spring_csv(sampled_csv(tmp_path / "one.csv", 201))
    two = load_spring_csv(sampled_csv(tmp_path / "two.csv", 401, two_sided=True))
    assert two.odd_extended and one.odd_extended  # mirrored samples: one half is interpolated
    cfg = configure(design("2R^R^R"), np.array([[0.1, 0.2], [-0.3, 0.1], [0.0, -0.25]]), (1, 1))
    ref = stiffness_range(configure(design("2R^R^R", spring=paper_spring()), cfg.x, (1, 1)))
    for law in (one, two):
        res = stiffness_range(configure(design("2R^R^R", spring=law), cfg.x, (1, 1)))
        np.testing.assert_allclose(res.sv, ref.sv, atol=1e-3)


def test_measured_example_mechanism_matches_the_builtin_3RRR():
    mech = load_mechanism(EXAMPLES / "3RhRR-measured.toml")
    ref = design("3R^RR")
    assert all(isinstance(c.joint.spring, MeasuredSpring) for c in mech.actuated)
    for sol in [(1, 1, 1), (2, 1, 2)]:
        assert abs(wssm(mech, sol, resolution=RES).wssm - wssm(ref, sol, resolution=RES).wssm) < 1e-3


def test_new_design_example_loads_and_runs():
    mech = load_mechanism(EXAMPLES / "via-sea-passive.toml")
    assert mech.n_legs == 3 and mech.has_via and mech.p == 2
    assert mech.symbol == "R^2RR+R^RR+RRR"
    res = wssm(mech, (1, 1, 1), resolution=RES)
    # two actuated coordinates: only the VIA's co-contraction varies the stiffness (SPEC 9.2)
    assert res.points > 0 and res.wssm == pytest.approx(math.log((3 * math.pi**2 - 5) / 5), abs=1e-9)


@pytest.mark.parametrize("gamma, torque, match", [
    ([0, 1, 2, 3], [0, 2, 1.5, 4], "not monotone"),
    ([0, 1, 1, 3], [0, 1, 2, 3], "strictly increasing"),
    ([0, 1, 2], [0.5, 1, 2], "s\\(0\\) = 0"),
    ([-2, -1, 0, 1, 2], [-3, -1, 0, 1, 2.5], "not odd"),
    ([0, 1, 2], [0, 1], "one length"),
])
def test_measured_spring_rejects_invalid_samples(gamma, torque, match):
    with pytest.raises(SpringLawError, match=match):
        MeasuredSpring(gamma, torque)


def test_measured_spring_is_not_extrapolated():
    with pytest.raises(SpringLawError, match="not extrapolated"):
        MeasuredSpring([0, 1, 2], [0, 1, 3], gamma_max=2.5)
    assert MeasuredSpring([0, 1, 2], [0, 1, 3], gamma_max=1.5).gamma_max == 1.5


def test_spring_from_spec_builds_measured_laws():
    law = spring_from_spec({"kind": "measured", "gamma": [0, 1, 2], "torque": [0, 1, 3]})
    assert isinstance(law, MeasuredSpring) and law.torque_max == pytest.approx(3.0)
    with pytest.raises(SpringLawError, match="needs keys gamma and torque"):
        spring_from_spec({"kind": "measured", "csv": "x.csv"})


# --------------------------------------------------------------------------------------------------
# bad files
# --------------------------------------------------------------------------------------------------
LEG1 = '[[legs]]\nbase = [-0.5, 0.0]\nr = 0.5\nl = 0.25\nbase_joint = "sea"\nelbow_joint = "passive"\n'
LEG2 = '[[legs]]\nbase = [0.5, 0.0]\nr = 0.5\nl = 0.25\nbase_joint = "sea"\nelbow_joint = "passive"\n'
PAPER = '[springs.paper]\nkind = "sine-cubic"\n'
GOOD = 'spring = "paper"\n' + PAPER + LEG1 + LEG2
GOOD_CSV = "gamma,torque\n0,0\n1,2\n2,5\n3,10\n"


BAD_FILES = [
    # missing keys
    ('spring = "paper"\n' + PAPER + LEG1 + LEG2.replace("r = 0.5\n", ""), None,
     ["[[legs]] #2.r", "missing key", "proximal link length"]),
    ('spring = "paper"\n' + PAPER, None, ["legs", "missing key"]),
    (PAPER + LEG1 + LEG2, None, ["[[legs]] #1.base_spring", "missing key", "needs a spring law"]),
    ('spring = "paper"\n' + PAPER + LEG1.replace('elbow_joint = "passive"\n', "") + LEG2, None,
     ["[[legs]] #1.elbow_joint", "missing key", "passive, sea, via"]),
    ('spring = {a = 5.0}\n' + LEG1 + LEG2, None, ["spring", "missing key 'kind'"]),
    # wrong types
    (GOOD.replace("r = 0.5\nl = 0.25\nbase_joint = \"sea\"\nelbow_joint = \"passive\"\n[[legs]]\nbase = [0.5",
                  "r = \"0.5\"\nl = 0.25\nbase_joint = \"sea\"\nelbow_joint = \"passive\"\n[[legs]]\nbase = [0.5"),
     None, ["[[legs]] #1.r", "expected a positive number", "'0.5' (a string)"]),
    (GOOD.replace("base = [0.5, 0.0]", "base = [0.5]"), None, ["[[legs]] #2.base", "two numbers [x, y]"]),
    (GOOD.replace("base = [0.5, 0.0]", 'base = [0.5, "up"]'), None, ["[[legs]] #2.base[2]", "(a string)"]),
    (GOOD.replace("l = 0.25", "l = -0.25", 1), None, ["[[legs]] #1.l", "expected a positive number"]),
    ('spring = "paper"\nlegs = 3\n' + PAPER, None, ["legs", "array of [[legs]] tables", "(an integer)"]),
    (GOOD.replace('kind = "sine-cubic"', 'kind = "sine-cubic"\na = "five"'), None,
     ["springs.paper", "must be a number"]),
    # unknown joint type, kinds, names and keys
    (GOOD.replace('base_joint = "sea"', 'base_joint = "spring"', 1), None,
     ["[[legs]] #1.base_joint", "unknown joint type", "passive, sea, via", "'spring'"]),
    (GOOD.replace('kind = "sine-cubic"', 'kind = "rubber"'), None, ["springs.paper.kind", "expected one of"]),
    (GOOD.replace('spring = "paper"', 'spring = "steel"'), None, ["spring", "defined: paper", "'steel'"]),
    (GOOD.replace("r = 0.5\n", "r = 0.5\nradius = 2\n", 1), None, ["[[legs]] #1.radius", "unknown key"]),
    ('colour = "red"\n' + GOOD, None, ["'colour'", "unknown top-level key"]),
    (GOOD.replace('elbow_joint = "passive"', 'elbow_joint = "passive"\nelbow_spring = "paper"', 1), None,
     ["[[legs]] #1.elbow_spring", "passive joint has no spring"]),
    # invalid laws, mechanisms and TOML
    (GOOD.replace('kind = "sine-cubic"', 'kind = "linear"\nk = -1.0'), None, ["springs.paper", "not positive"]),
    ('spring = "paper"\n' + PAPER + LEG1, None, ["legs", "at least 2"]),
    ('spring = "paper"\n' + PAPER + LEG1 + LEG1, None, ["same base"]),
    ('spring = "paper"\n' + PAPER + LEG1 + LEG2.replace('"sea"', '"passive"'), None, ["actuated joint"]),
    ('name = "x"\nspring = \n' + LEG1, None, ["not valid TOML", "line 2"]),
    # measured laws from CSV files
    ('spring = {kind = "measured", csv = "law.csv"}\n' + LEG1 + LEG2, "gamma,torque\n0,0\n1,2\n2,1.5\n3,4\n",
     ["law.csv", "line 4", "not monotone", "spring.csv"]),
    ('spring = {kind = "measured", csv = "law.csv"}\n' + LEG1 + LEG2, "0,0\n2,2\n1,3\n",
     ["law.csv", "line 3", "strictly increasing deflection"]),
    ('spring = {kind = "measured", csv = "law.csv"}\n' + LEG1 + LEG2, "0,0,0,0\n1,2,3,4\n",
     ["law.csv", "line 1", "expected 2 columns"]),
    ('spring = {kind = "measured", csv = "law.csv"}\n' + LEG1 + LEG2, "gamma,torque\n0,0\n1,two\n",
     ["law.csv", "line 3", "two numbers"]),
    ('spring = {kind = "measured", csv = "law.csv"}\n' + LEG1 + LEG2, "0,1\n1,2\n2,4\n",
     ["law.csv", "s(0) = 0"]),
    ('spring = {kind = "measured", csv = "missing.csv"}\n' + LEG1 + LEG2, None, ["missing.csv", "cannot read"]),
    ('spring = {kind = "measured", csv = "law.csv", gamma_max = 9.0}\n' + LEG1 + LEG2, GOOD_CSV,
     ["law.csv", "not extrapolated"]),
    ('spring = {kind = "measured", csv = "law.csv", torque = [1, 2]}\n' + LEG1 + LEG2, GOOD_CSV,
     ["either csv or gamma and torque"]),
    ('spring = {kind = "measured", gamma = [0, 1, 2]}\n' + LEG1 + LEG2, None, ["missing key 'torque'"]),
    ('spring = {kind = "measured", gamma = [0, 1, 2], torque = [0, "a", 2]}\n' + LEG1 + LEG2, None,
     ["spring.torque", "array of numbers"]),
]
BAD_IDS = [
    "missing-r", "missing-legs", "missing-spring", "missing-elbow-joint", "missing-kind", "r-string",
    "base-short", "base-string", "l-negative", "legs-int", "param-string", "unknown-joint", "unknown-kind",
    "unknown-spring-name", "unknown-leg-key", "unknown-top-key", "spring-on-passive", "invalid-law",
    "one-leg", "same-base", "one-actuated", "bad-toml", "csv-non-monotone", "csv-unsorted", "csv-3-columns",
    "csv-not-number", "csv-offset", "csv-missing", "csv-extrapolate", "csv-and-arrays",
    "arrays-missing-torque", "arrays-bad-type",
]


@pytest.mark.parametrize("text, csv_text, expected", BAD_FILES, ids=BAD_IDS)
def test_bad_files_give_clear_errors(tmp_path, text, csv_text, expected):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    if csv_text is not None:
        (tmp_path / "law.csv").write_text(csv_text)
    with pytest.raises(FileFormatError) as info:
        load_mechanism(path)
    msg = str(info.value)
    assert msg.startswith(str(path)) or str(path) in msg
    for part in expected:
        assert part in msg, (part, msg)
    assert "\n" not in msg


def test_good_file_of_the_error_table_loads(tmp_path):
    """The base text of the table above is valid, so each error comes from its one change."""
    (tmp_path / "good.toml").write_text(GOOD)
    assert load_mechanism(tmp_path / "good.toml").p == 2
    (tmp_path / "law.csv").write_text(GOOD_CSV)
    (tmp_path / "m.toml").write_text('spring = {kind = "measured", csv = "law.csv"}\n' + LEG1 + LEG2)
    assert isinstance(load_mechanism(tmp_path / "m.toml").legs[0].base_joint.spring, MeasuredSpring)


def test_read_spring_csv_skips_comments_and_header(tmp_path):
    p = tmp_path / "c.csv"
    p.write_text("# bench test 3\n\ndeflection (rad), torque (Nm)\n0, 0\n# midway\n0.5, 1.0\n1.0, 3.0\n")
    g, t = read_spring_csv(p)
    np.testing.assert_array_equal(g, [0, 0.5, 1.0])
    np.testing.assert_array_equal(t, [0, 1.0, 3.0])


def test_write_spring_csv_round_trip(tmp_path):
    law = CubicSpring(k1=2.0, k3=0.5, gamma_max=2.0)
    write_spring_csv(law, tmp_path / "w.csv", samples=301)
    back = load_spring_csv(tmp_path / "w.csv")
    g = np.linspace(-2, 2, 41)
    np.testing.assert_allclose(back.torque(g), law.torque(g), rtol=1e-6, atol=1e-9)


@pytest.mark.parametrize("argv_tail", [
    ["point", "--at", "0.1,0.1"],
    ["table", "--resolution", "21"],
])
def test_cli_bad_file_is_one_line_and_exit_2(tmp_path, capsys, argv_tail):
    path = tmp_path / "bad.toml"
    path.write_text(GOOD.replace('base_joint = "sea"', 'base_joint = "hydraulic"', 1))
    status = main([argv_tail[0], "--mechanism", str(path)] + argv_tail[1:])
    err = capsys.readouterr().err
    assert status == 2
    assert err.count("\n") == 1 and err.startswith("vsmlab: error: ") and "Traceback" not in err
    assert "hydraulic" in err and "[[legs]] #1.base_joint" in err


def test_cli_table_with_mechanism_files(tmp_path, capsys):
    out = tmp_path / "t.json"
    status = main(["table", "--design", "3R^RR", "--mechanism", str(EXAMPLES / "3RhRR-measured.toml"),
                   "--resolution", "21", "--format", "json", "--output", str(out)])
    assert status == 0
    import json
    rows = json.loads(out.read_text())["rows"]
    by = {(r["design"], tuple(r["solution"])): r["wssm"] for r in rows}
    assert len(rows) == 16
    for sol in design("3R^RR").solutions():
        assert abs(by[("3R^RR (measured springs)", sol)] - by[("3R^RR", sol)]) < 1e-3


def test_cli_table_rejects_a_duplicate_name(capsys):
    status = main(["table", "--design", "3R^RR", "--mechanism", str(example_path("3R^RR")), "--resolution", "21"])
    assert status == 2 and "already in the table" in capsys.readouterr().err
