"""``vsmlab spring fit``: the fit of noisy measurements, its residuals, the law and the figure, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from vsmlab.io import load_spring_csv


def test_spring_fit_round_trip(run_cli, examples_dir, tmp_path):
    law, plot = tmp_path / "law.csv", tmp_path / "fit.png"
    status, out, err = run_cli("spring", "fit", examples_dir / "noisy_spring.csv", "--stiffening",
                               "--output", law, "--plot", plot)
    assert status == 0, err
    assert "stiffening fit" in out and "RMS" in out and "max |r|" in out
    assert "non-decreasing in |deflection|" in out and "warning" not in err
    rms = float(out.split("RMS ")[1].split(",")[0])
    assert 0.2 < rms < 0.6  # the example's noise has sd 0.4
    spring = load_spring_csv(law)
    assert spring.is_stiffening
    x = np.linspace(0, np.pi, 101)
    assert np.max(np.abs(spring.torque(x) - (5 * np.sin(x) + x ** 3))) < 1.2
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # the law file works in a mechanism file as any spring CSV does
    (tmp_path / "m.toml").write_text(f'spring = {{kind = "measured", csv = "{law.name}"}}\n' + "".join(
        f'[[legs]]\nbase = [{x!r}, {y!r}]\nr = 0.5\nl = 0.25\nbase_joint = "sea"\nelbow_joint = "passive"\n'
        for x, y in ((0.0, 0.5), (-0.4330127018922194, -0.25), (0.4330127018922192, -0.25))))
    status, out, err = run_cli("point", "--mechanism", tmp_path / "m.toml", "--solution", "1-1-1", "--at", "0,0")
    assert status == 0, err
    assert "warning" not in err


def test_monotone_fit_warns_when_the_stiffness_is_not_monotone(run_cli, examples_dir):
    status, out, err = run_cli("spring", "fit", examples_dir / "noisy_spring.csv")
    assert status == 0
    assert "not monotone in |deflection|" in out
    assert err.count("warning") == 1 and "--stiffening" in err


def test_a_not_stiffening_law_in_a_mechanism_file_is_said_once(run_cli, examples_dir, tmp_path):
    (tmp_path / "m.toml").write_text(
        f'spring = {{kind = "measured", csv = "{examples_dir / "noisy_spring.csv"}", fit = "monotone"}}\n' + "".join(
            f'[[legs]]\nbase = [{x!r}, {y!r}]\nr = 0.5\nl = 0.25\nbase_joint = "sea"\nelbow_joint = "passive"\n'
            for x, y in ((0.0, 0.5), (-0.4330127018922194, -0.25), (0.4330127018922192, -0.25))))
    status, out, err = run_cli("point", "--mechanism", tmp_path / "m.toml", "--solution", "1-1-1", "--at", "0,0")
    assert status == 0, err
    lines = [line for line in err.splitlines() if "warning" in line]
    assert len(lines) == 1 and "not monotone in |deflection|" in lines[0] and "zero preload" in lines[0]


@pytest.mark.parametrize("extra, match", [
    (["--output", "law.txt"], "allowed: .csv"),
    (["--plot", "fit.gif"], "allowed: .png"),
    (["--output", "/nonexistent-folder/law.csv"], "does not exist"),
    (["--pieces", "0"], "--pieces"),
    (["--gamma-max", "-1"], "--gamma-max"),
    (["--gamma-max", "9"], "gamma_max"),
])
def test_bad_options_are_one_line_exit_2_and_no_file(run_cli, examples_dir, tmp_path, monkeypatch, extra, match):
    monkeypatch.chdir(tmp_path)
    status, out, err = run_cli("spring", "fit", examples_dir / "noisy_spring.csv", "--plot", "ok.png", *extra)
    assert status == 2
    assert len(err.strip().splitlines()) == 1 and err.startswith("vsmlab: error:") and match in err
    assert not any(tmp_path.iterdir())  # checked before the fit: nothing written


@pytest.mark.parametrize("text, match", [
    ("gamma,torque\n0.1,1\n0.2,2\n", "at least 3 samples"),
    ("gamma,torque\n0.1,1\n0.2,abc\n", "numbers"),
    ("0.1;1\n", "2 columns"),
])
def test_bad_data_is_one_line_exit_2(run_cli, tmp_path, text, match):
    data = tmp_path / "data.csv"
    data.write_text(text)
    status, out, err = run_cli("spring", "fit", data)
    assert status == 2 and len(err.strip().splitlines()) == 1 and match in err
    status, out, err = run_cli("spring", "fit", tmp_path / "missing.csv")
    assert status == 2 and "cannot read" in err


def test_spring_without_action_prints_help(run_cli):
    status, out, err = run_cli("spring")
    assert status == 0 and "fit" in out
