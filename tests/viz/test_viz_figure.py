"""Tests of vsmlab.viz._figure: figure_format (the one check of figure extensions) and save_figure."""

import os
import xml.etree.ElementTree as ET

import pytest
from matplotlib.figure import Figure

from vsmlab.errors import OptionError
from vsmlab.viz import FIGURE_FORMATS, figure_format, save_figure


@pytest.fixture(scope="module")
def small_fig():
    fig = Figure(figsize=(3.0, 2.0))
    fig.add_subplot().plot([0, 1], [0, 1])
    return fig


@pytest.mark.parametrize("name,fmt", [("a.png", "png"), ("a.SVG", "svg"), ("dir.pdf/a.pdf", "pdf")])
def test_figure_format(name, fmt):
    assert figure_format(name) == fmt and fmt in FIGURE_FORMATS


@pytest.mark.parametrize("name,got", [("f.jpg", "extension '.jpg'"), ("f", "no extension"),
                                      ("f.png.txt", "extension '.txt'"), ("f.eps", "extension '.eps'")])
def test_figure_format_rejects_other_extensions(name, got):
    with pytest.raises(OptionError) as info:
        figure_format(name)
    assert str(info.value) == f"cannot write a figure to {name!r}: {got}; allowed: .png, .svg, .pdf"


@pytest.mark.parametrize("ext", ["png", "svg", "pdf", "PNG"])
def test_save_figure_formats(tmp_path, small_fig, ext):
    path = tmp_path / f"f.{ext}"
    assert save_figure(small_fig, path, dpi=40) == str(path)
    raw = path.read_bytes()
    if ext.lower() == "png":
        from PIL import Image
        with Image.open(path) as im:
            assert im.format == "PNG" and im.size == (120, 80)
    elif ext == "svg":
        assert ET.fromstring(raw).tag.endswith("svg")
    else:
        assert raw.startswith(b"%PDF")
    assert sorted(os.listdir(tmp_path)) == [path.name]  # no temporary file left


def test_save_figure_default_dpi_is_150(tmp_path, small_fig):
    from PIL import Image
    save_figure(small_fig, tmp_path / "f.png")
    with Image.open(tmp_path / "f.png") as im:
        assert im.size == (450, 300)


@pytest.mark.parametrize("ext,date", [("svg", b"<dc:date>"), ("pdf", b"/CreationDate")])
def test_save_figure_writes_no_date(tmp_path, small_fig, ext, date):
    save_figure(small_fig, tmp_path / f"f.{ext}")
    assert date not in (tmp_path / f"f.{ext}").read_bytes()


@pytest.mark.parametrize("name", ["f.jpg", "f", "f.png.txt", "f.eps"])
def test_save_figure_rejects_other_extensions(tmp_path, small_fig, name):
    with pytest.raises(OptionError, match=r"allowed: \.png, \.svg, \.pdf"):
        save_figure(small_fig, tmp_path / name)
    assert os.listdir(tmp_path) == []


def test_save_figure_failure_leaves_no_file(tmp_path, small_fig, monkeypatch):
    def broken(fh, **kw):
        fh.write(b"half")
        raise RuntimeError("renderer crashed")
    monkeypatch.setattr(small_fig, "savefig", broken)
    with pytest.raises(RuntimeError):
        save_figure(small_fig, tmp_path / "f.png")
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize("dpi", [0, -5, "x", float("nan"), None])
def test_save_figure_rejects_bad_dpi(tmp_path, small_fig, dpi):
    with pytest.raises(OptionError, match="dpi"):
        save_figure(small_fig, tmp_path / "f.png", dpi=dpi)
    assert os.listdir(tmp_path) == []


def test_save_figure_missing_folder(tmp_path, small_fig):
    with pytest.raises(OptionError, match="does not exist"):
        save_figure(small_fig, tmp_path / "missing" / "f.png")
