"""Output paths are checked before the work (folder, write permission, extension), and a command's files are
written all or none (issue 25)."""

from __future__ import annotations

import os
import tempfile

import pytest

from vsmlab.errors import OptionError
from vsmlab.io import atomic_group, atomic_write, check_writable


@pytest.fixture
def read_only(tmp_path, monkeypatch):
    """A folder in which no file can be created (a probe there fails as on a read-only file system)."""
    folder = tmp_path / "ro"
    folder.mkdir()
    real = tempfile.mkstemp

    def mkstemp(*args, dir=None, **kwargs):
        if dir is not None and os.path.abspath(dir) == str(folder):
            raise PermissionError(13, "Permission denied")
        return real(*args, dir=dir, **kwargs)

    monkeypatch.setattr(tempfile, "mkstemp", mkstemp)
    return folder


@pytest.fixture
def no_work(monkeypatch):
    """Make every map computation an error: a command that checks its outputs first never gets there."""
    import vsmlab.viz

    def refuse(*args, **kwargs):
        raise AssertionError("the map was computed before the output paths were checked")

    monkeypatch.setattr(vsmlab.viz, "map_quantity", refuse)


def _one_error_line(status, err, *parts):
    assert status == 2, err
    assert err.count("\n") == 1 and err.startswith("vsmlab: error: ")
    for part in parts:
        assert part in err


def test_check_writable(read_only, tmp_path):
    assert check_writable(tmp_path / "a.png") == str(tmp_path / "a.png")
    with pytest.raises(OptionError, match="cannot write in folder .*Permission denied"):
        check_writable(read_only / "a.png", "--output")
    with pytest.raises(OptionError, match="does not exist"):
        check_writable(tmp_path / "missing" / "a.png")
    with pytest.raises(OptionError, match="it is a folder"):
        check_writable(tmp_path)
    assert sorted(os.listdir(tmp_path)) == ["ro"]  # the probe file is gone


def test_atomic_group_writes_all_or_none(tmp_path):
    with atomic_group():
        for name in ("a.txt", "b.txt"):
            with atomic_write(tmp_path / name) as fh:
                fh.write(name)
        assert os.listdir(tmp_path) != ["a.txt", "b.txt"] and not (tmp_path / "a.txt").exists()  # not yet
    assert (tmp_path / "a.txt").read_text() == "a.txt" and (tmp_path / "b.txt").read_text() == "b.txt"
    (tmp_path / "a.txt").write_text("old")
    with pytest.raises(RuntimeError):
        with atomic_group():
            with atomic_write(tmp_path / "a.txt") as fh:
                fh.write("new")
            raise RuntimeError("the second file failed")
    assert (tmp_path / "a.txt").read_text() == "old" and sorted(os.listdir(tmp_path)) == ["a.txt", "b.txt"]


@pytest.mark.parametrize("option", ["--output", "--data"])
def test_map_checks_both_outputs_before_computing(run_cli, tmp_path, read_only, no_work, option):
    paths = {"--output": tmp_path / "ok.png", "--data": tmp_path / "ok.csv"}
    paths[option] = read_only / ("x.png" if option == "--output" else "x.csv")
    status, out, err = run_cli("map", "4R^RR", "--cells", "200", "--output", paths["--output"],
                               "--data", paths["--data"])
    _one_error_line(status, err, option, "cannot write in folder")
    assert sorted(os.listdir(tmp_path)) == ["ro"] and not os.listdir(read_only)


def test_map_with_a_failing_data_file_writes_no_figure(run_cli, tmp_path, monkeypatch):
    import vsmlab.io

    def broken(path, *args, **kwargs):
        with atomic_write(path) as fh:
            fh.write("x,y\n")
            raise OptionError(f"cannot write {os.fspath(path)!r}: No space left on device")

    monkeypatch.setattr(vsmlab.io, "write_map_data", broken)
    status, out, err = run_cli("map", "3R^RR", "--cells", "20", "--output", tmp_path / "m.png",
                               "--data", tmp_path / "m.csv")
    _one_error_line(status, err, "No space left")
    assert os.listdir(tmp_path) == []  # neither the figure nor the data, nor a temporary file


def test_map_writes_both(run_cli, tmp_path):
    status, out, err = run_cli("map", "3R^RR", "--cells", "20", "--output", tmp_path / "m.png",
                               "--data", tmp_path / "m.csv")
    assert status == 0, err
    assert sorted(os.listdir(tmp_path)) == ["m.csv", "m.png"]
    assert err.index("wrote") < err.index("m.csv")


@pytest.mark.parametrize("argv, option", [
    (["draw", "3R^RR", "--output", "{ro}/d.png"], "--output"),
    (["map", "3R^RR", "--quantity", "orientation-range", "--platform", "0.1", "--output", "{tmp}/o.png",
      "--data", "{ro}/o.csv"], "--data"),
    (["reach", "4R^RR", "--at", "0,0", "--output", "{tmp}/r.png", "--data", "{ro}/r.csv"], "--data"),
    (["reach", "4R^RR", "--at", "0,0", "--output", "{ro}/r.png"], "--output"),
    (["preload", "4R^RR", "--path", "{tmp}/path.csv", "--output", "{tmp}/p.csv", "--plot", "{ro}/p.png"], "--plot"),
    (["preload", "4R^RR", "--path", "{tmp}/path.csv", "--output", "{ro}/p.csv", "--plot", "{tmp}/p.png"],
     "--output"),
    (["sweep", "3R^RR", "--r", "0.5", "--l", "0.25", "--scheduler", "serial", "--output", "{ro}/s.csv"], "--output"),
    (["sweep", "3R^RR", "--r", "0.5", "--l", "0.25", "--scheduler", "serial", "--output", "{tmp}/s.csv",
      "--plot", "{ro}/s.png"], "--plot"),
    (["spring", "fit", "{examples}/noisy_spring.csv", "--output", "{tmp}/law.csv", "--plot", "{ro}/f.png"],
     "--plot"),
])
def test_every_command_checks_its_outputs_first(run_cli, tmp_path, read_only, examples_dir, argv, option):
    (tmp_path / "path.csv").write_text("x,y,lndet\n0,0,9.5\n0.02,0,9.5\n")
    before = sorted(os.listdir(tmp_path))
    argv = [a.format(ro=read_only, tmp=tmp_path, examples=examples_dir) for a in argv]
    status, out, err = run_cli(*argv)
    _one_error_line(status, err, option, "cannot write in folder")
    assert sorted(os.listdir(tmp_path)) == before and not os.listdir(read_only)


def test_reproduce_into_a_folder_it_cannot_write(run_cli, tmp_path, monkeypatch):
    monkeypatch.setattr(os, "access", lambda path, mode: False)
    status, out, err = run_cli("reproduce", "--output", tmp_path / "rep")
    _one_error_line(status, err, "is not writable")
