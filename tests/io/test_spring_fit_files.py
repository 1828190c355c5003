"""Measurements in files: the fit from a CSV, the three-column law CSV, fit = "monotone" in mechanism files."""

from __future__ import annotations

import numpy as np
import pytest

from vsmlab.errors import FileFormatError
from vsmlab.io import (fit_spring_csv, load_mechanism, load_spring_csv, mechanism_to_toml, read_spring_csv,
                       write_spring_csv)


@pytest.fixture
def noisy(examples_dir):
    return examples_dir / "noisy_spring.csv"


def test_noisy_csv_is_refused_with_a_way_forward(noisy):
    with pytest.raises(FileFormatError, match=r"not monotone.*vsmlab spring fit.*fit = \"monotone\""):
        load_spring_csv(noisy)


def test_fitted_law_csv_reads_back_as_the_same_law(noisy, tmp_path):
    fit = fit_spring_csv(noisy, stiffening=True)
    out = tmp_path / "law.csv"
    write_spring_csv(fit.law, out, comment="a comment\nof two lines")
    text = out.read_text()
    assert "gamma,torque,stiffness" in text and "# of two lines" in text
    back = load_spring_csv(out)
    x = np.linspace(-back.gamma_max, back.gamma_max, 1001)
    np.testing.assert_array_equal(back.torque(x), fit.law.torque(x))
    assert back.is_stiffening and back == fit.law
    g, t, k = read_spring_csv(out, slopes=True)
    assert k is not None and k.shape == g.shape
    assert read_spring_csv(noisy, measurements=True, slopes=True)[2] is None


def test_measurements_in_any_order(tmp_path, noisy):
    g, t = read_spring_csv(noisy, measurements=True)
    shuffled = tmp_path / "shuffled.csv"
    order = np.random.default_rng(0).permutation(g.size)
    shuffled.write_text("".join(f"{float(g[i])!r},{float(t[i])!r}\n" for i in order))
    a, b = fit_spring_csv(noisy), fit_spring_csv(shuffled)
    x = np.linspace(0, a.law.gamma_max, 101)
    np.testing.assert_allclose(a.law.torque(x), b.law.torque(x), rtol=1e-9)


@pytest.mark.parametrize("text, match", [
    ("0.1,1,2,3\n", "expected 2 columns"),
    ("0.1,1\n0.2\n", "expected 2 columns"),
    ("0.1,1\n0.2,x\n", "expected two numbers"),
    ("0.1,1\n0.2,2\n", "at least 3 samples"),
])
def test_bad_measurement_files(tmp_path, text, match):
    p = tmp_path / "m.csv"
    p.write_text(text)
    with pytest.raises(FileFormatError, match=match):
        fit_spring_csv(p)


def test_three_column_csv_with_mixed_widths_is_refused(tmp_path):
    p = tmp_path / "law.csv"
    p.write_text("0,0,1\n0.1,0.1\n")
    with pytest.raises(FileFormatError, match="3 columns, as the lines before"):
        load_spring_csv(p)


_LEGS = "".join(f"""
[[legs]]
base = [{x!r}, {y!r}]
r = 0.5
l = 0.25
base_joint = "sea"
elbow_joint = "passive"
""" for x, y in ((0.0, 0.5), (-0.4330127018922194, -0.25), (0.4330127018922192, -0.25)))


@pytest.mark.parametrize("fit", ["monotone", "stiffening"])
def test_fit_key_in_a_mechanism_file_and_its_round_trip(tmp_path, noisy, fit):
    (tmp_path / "noisy.csv").write_text(noisy.read_text())
    path = tmp_path / "m.toml"
    path.write_text(f'spring = "bench"\n[springs.bench]\nkind = "measured"\ncsv = "noisy.csv"\nfit = "{fit}"\n' + _LEGS)
    mech = load_mechanism(path)
    law = mech.actuated[0].joint.spring
    assert law.fit == fit and (law.is_stiffening or fit == "monotone")
    text = mechanism_to_toml(mech, str(tmp_path))
    assert 'csv = "noisy.csv"' in text and f'fit = "{fit}"' in text
    again = tmp_path / "again.toml"
    again.write_text(text)
    assert load_mechanism(again) == mech
    # without the measurements file, the exact samples with their slopes
    inline = mechanism_to_toml(mech, "/")
    (tmp_path / "noisy.csv").unlink()
    text2 = mechanism_to_toml(mech, str(tmp_path))
    assert "stiffness = [" in text2 and "fit =" not in text2 and inline
    again.write_text(text2)
    assert load_mechanism(again) == mech


@pytest.mark.parametrize("extra, match", [
    ('fit = "smooth"', "fit"),
    ('fit = "monotone"\nstiffness = [1.0, 1.0]', "not both"),
])
def test_bad_fit_keys(tmp_path, noisy, extra, match):
    (tmp_path / "noisy.csv").write_text(noisy.read_text())
    path = tmp_path / "m.toml"
    path.write_text(f'spring = "bench"\n[springs.bench]\nkind = "measured"\ncsv = "noisy.csv"\n{extra}\n' + _LEGS)
    with pytest.raises(FileFormatError, match=match):
        load_mechanism(path)


def test_inline_measurements_with_fit(tmp_path, noisy):
    g, t = read_spring_csv(noisy, measurements=True)
    path = tmp_path / "m.toml"
    path.write_text(f'spring = "bench"\n[springs.bench]\nkind = "measured"\ngamma = {g.tolist()}\ntorque = {t.tolist()}\n'
                    f'fit = "stiffening"\n' + _LEGS)
    assert load_mechanism(path).actuated[0].joint.spring.is_stiffening
