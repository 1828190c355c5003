"""Tests of writing the reproduction report (vsmlab.report.write_report) and of `vsmlab reproduce`."""

from __future__ import annotations

import dataclasses
import os

import numpy as np
import pytest
from PIL import Image

import vsmlab.report
from vsmlab.analysis import OURS_CONSISTENT, OURS_PAPER, SAME_AREA_RTOL, StiffnessTable, paper_preload_net_force
from vsmlab.cli import main
from vsmlab.errors import OptionError
from vsmlab.model import DESIGN_IDS, DESIGNS, PAPER_GEOMETRIES
from vsmlab.report import SV_MAP_GEOMETRY, ReportResult, prepare_output_dir, write_report
from vsmlab.report import _build

RES = 21  # fast; the report's logic does not depend on the resolution
FIGURE_CELLS = 60  # the maps' fitted grids, coarse for speed


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    return write_report(tmp_path_factory.mktemp("report"), resolution=RES, figure_cells=FIGURE_CELLS)


def _table_with(table, design_id, *, wssm):
    """A copy of a table with one design's wssm changed: wssm is a function (solution, value) -> value."""
    return dataclasses.replace(table, rows=tuple(
        dataclasses.replace(r, wssm=wssm(r.solution, r.wssm)) if r.design == design_id else r for r in table.rows))


# --------------------------------------------------------------------------------------------------
# files
# --------------------------------------------------------------------------------------------------
def test_result_lists_the_files(result):
    assert isinstance(result, ReportResult)
    assert result.markdown.name == "report.md" and result.markdown.is_file()
    assert result.html.name == "report.html" and result.html.is_file()
    assert {p.name for p in result.figures} == {"figure4.png", "design_overview.png", "base_geometry.png",
                                               f"sv_maps_{SV_MAP_GEOMETRY}.png", f"sv_maps_{SV_MAP_GEOMETRY}_load.png",
                                               "orientation_map.png"}
    for p in result.figures:
        assert p.parent == result.out_dir
        with Image.open(p) as im:
            im.verify()
        with Image.open(p) as im:
            assert im.format == "PNG" and im.size[0] > 300 and im.size[1] > 200
    with pytest.raises(dataclasses.FrozenInstanceError):
        result.resolution = 3


def test_files_are_readable_like_normal_files(result):
    umask = os.umask(0)
    os.umask(umask)
    for p in [result.markdown, result.html, *result.figures]:
        assert (p.stat().st_mode & 0o777) == 0o666 & ~umask, p.name


def test_timings_cover_every_step(result):
    names = [name for name, _ in result.timings]
    assert sum(name.startswith("Table 1,") for name in names) == 4
    assert sum(name.startswith("Table 1 under load") for name in names) == 6  # 3 loads (with none) x 2
    for word in ("net force", "Figure 4", "design overview", "sv maps", "write report"):
        assert any(word in name for name in names), word
    seconds = np.array([t for _, t in result.timings])
    assert np.all(seconds >= 0) and result.total_seconds >= seconds.sum() * 0.999


def test_four_tables_are_computed_at_the_resolution(result):
    for space in ("consistent", "paper"):
        for g, geometry in PAPER_GEOMETRIES.items():
            t = result.tables[space][g]
            assert isinstance(t, StiffnessTable)
            assert t.preload_space == space and t.resolution == RES and t.geometry == geometry
            assert len(t.rows) == sum(2 ** DESIGNS[d].n_legs for d in DESIGN_IDS)


def test_net_forces_are_those_of_the_library(result):
    assert result.net_forces == paper_preload_net_force(DESIGN_IDS, resolution=RES)


def test_the_facade_exports_the_builders():
    assert vsmlab.report.write_report is _build.write_report
    for name in ("write_report", "prepare_output_dir", "ReportResult", "build_document", "render_markdown",
                 "render_html", "Document", "SV_MAP_GEOMETRY"):
        assert name in vsmlab.report.__all__ and hasattr(vsmlab.report, name)


# --------------------------------------------------------------------------------------------------
# the conclusions are computed
# --------------------------------------------------------------------------------------------------
def test_conclusions_match_a_direct_recomputation(result):
    for space, source in (("consistent", OURS_CONSISTENT), ("paper", OURS_PAPER)):
        for g in PAPER_GEOMETRIES:
            t = result.tables[space][g]
            mean = {d: np.mean([r.wssm for r in t.rows if r.design == d]) for d in DESIGN_IDS}
            area = {d: np.mean([r.area for r in t.rows if r.design == d]) for d in DESIGN_IDS}
            got = {c.key: c.holds for c in result.conclusions if c.source == source and c.geometry == g}
            assert got["redundancy-two"] == bool(mean["2R^2RR"] > max(mean["2R^R^R"], mean["4R^RR"]))
            assert got["redundancy-one"] == bool(mean["R^2RR+R^RR"] < min(mean["R^R^R+R^RR"], mean["3R^RR"]))
            assert got["activated-varies-more"] == bool(mean["R^R^R+R^RR"] > mean["R^2RR+R^RR"])
            assert got["4RRR-confined"] == bool(area["4R^RR"] < min(area["2R^2RR"], area["2R^R^R"]))
            rel = abs(area["R^R^R+R^RR"] - area["R^2RR+R^RR"]) / area["R^2RR+R^RR"]
            assert got["activated-same-workspace"] == bool(rel <= SAME_AREA_RTOL)


def test_a_monkeypatched_table_flips_the_report(result, tmp_path, monkeypatch):
    real = _build.stiffness_table

    def lowered(designs, **kw):  # 2R^2RR made the least varying design
        return _table_with(real(designs, **kw), "2R^2RR", wssm=lambda s, w: 0.5)

    monkeypatch.setattr(_build, "stiffness_table", lowered)
    monkeypatch.setattr(_build, "draw_figures", lambda out, n, cells, clock, loaded=None: [])
    flipped = write_report(tmp_path, resolution=RES, loads=())
    for source in (OURS_CONSISTENT, OURS_PAPER):
        for g in PAPER_GEOMETRIES:
            was = {c.key: c.holds for c in result.conclusions if c.source == source and c.geometry == g}
            now = {c.key: c.holds for c in flipped.conclusions if c.source == source and c.geometry == g}
            assert was["redundancy-two"] is True and now["redundancy-two"] is False
            assert was["via-twice"] is True and now["via-twice"] is False
    html_text = flipped.html.read_text(encoding="utf-8")
    claim = [c for c in flipped.conclusions if c.key == "redundancy-two"][0].claim
    block = html_text.split(claim, 1)[1].split("</table>", 1)[0]
    assert "does not hold" in block and "mean 0.500" in block


# --------------------------------------------------------------------------------------------------
# figures
# --------------------------------------------------------------------------------------------------
def test_sv_maps_share_one_colour_scale():
    from vsmlab.viz import sv_maps_figure

    r, l, e = PAPER_GEOMETRIES[SV_MAP_GEOMETRY]
    fig, vmin, vmax = sv_maps_figure(DESIGN_IDS, r=r, l=l, e=e, resolution=RES, geometry=SV_MAP_GEOMETRY)
    panels = [ax for ax in fig.axes if ax.images]
    assert len(panels) == len(DESIGN_IDS)
    assert [ax.get_title().split(",")[0] for ax in panels] == list(DESIGN_IDS)
    assert all(ax.images[0].get_clim() == (vmin, vmax) for ax in panels) and vmin < vmax
    assert fig.get_suptitle().startswith(f"sv over the workspace, geometry {SV_MAP_GEOMETRY}: r={r:g}")


def test_sv_maps_default_to_fitted_grids_with_one_legend():
    from vsmlab.viz import sv_maps_figure

    fig, _, _ = sv_maps_figure(["R^2RR+R^RR", "4R^RR"], r=0.5, l=0.25, e=0.5, cells=50)
    panels = [ax for ax in fig.axes if ax.images]
    assert all(max(ax.images[0].get_array().shape) == 51 for ax in panels)
    assert "grids fitted to each workspace (50 cells across, " in fig.get_suptitle()
    assert len(fig.legends) == 1 and all(ax.get_legend() is None for ax in panels)
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert len(labels) == len(set(labels)) and "singular (condition index < 1e-4)" in labels
    fig, _, _ = sv_maps_figure(["3R^RR"], r=0.5, l=0.25, e=0.5, resolution=RES)
    assert fig.get_suptitle().endswith(f"paper grid N={RES}")


def test_map_captions_say_which_grid(result):
    from vsmlab.report._build import grid_caption

    text = result.markdown.read_text(encoding="utf-8")
    caption = grid_caption(FIGURE_CELLS, RES)
    assert "fitted to the workspace's bounding box, 60 square cells across" in caption and f"N = {RES}" in caption
    assert text.count(caption) == 2  # Figure 4 and the sv maps
    assert "singular curve of the VIA designs" in text


def test_sv_maps_of_fewer_designs_hide_the_spare_panels():
    from vsmlab.errors import InputError
    from vsmlab.viz import sv_maps_figure

    fig, _, _ = sv_maps_figure(["3R^RR", "4R^RR"], r=0.5, l=0.25, e=0.5, resolution=RES)
    assert len([ax for ax in fig.axes if ax.images]) == 2
    with pytest.raises(InputError):
        sv_maps_figure([], r=0.5, l=0.25, e=0.5, resolution=RES)


# --------------------------------------------------------------------------------------------------
# output folder and command line
# --------------------------------------------------------------------------------------------------
def test_prepare_output_dir(tmp_path):
    assert prepare_output_dir(tmp_path / "a" / "b") == tmp_path / "a" / "b" and (tmp_path / "a" / "b").is_dir()
    (tmp_path / "file").write_text("x")
    with pytest.raises(OptionError, match="not a folder"):
        prepare_output_dir(tmp_path / "file")


def test_cli_reproduce_writes_the_report(tmp_path, capsys):
    out = tmp_path / "new" / "out"
    assert main(["reproduce", "--output", str(out), "--resolution", str(RES)]) == 0
    stdout = capsys.readouterr().out
    assert str(out / "report.html") in stdout and str(out / "report.md") in stdout
    names = {p.name for p in out.iterdir()}
    assert {"report.html", "report.md", "figure4.png", "design_overview.png", "base_geometry.png"} <= names
    assert not [n for n in names if n.startswith(".vsmlab-")]  # no temporary file left


@pytest.mark.parametrize("args, words", [
    (["--resolution", "1"], "resolution"),
    (["--resolution", "x"], "invalid int"),
    (["--loaded-resolution", "1"], "resolution"),
    (["--output", "FILE"], "not a folder"),
])
def test_cli_reproduce_bad_input_is_one_line(tmp_path, run_cli, args, words):
    (tmp_path / "FILE").write_text("keep me")
    args = [str(tmp_path / a) if a == "FILE" else a for a in args]
    if "--output" not in args:
        args += ["--output", str(tmp_path / "out")]
    status, _, err = run_cli("reproduce", *args)
    assert status == 2
    assert err.count("\n") == 1 and err.startswith("vsmlab: error:") and words in err
    assert "Traceback" not in err
    assert (tmp_path / "FILE").read_text() == "keep me"
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


# --------------------------------------------------------------------------------------------------
# Table 1 under a load (issue 11)
# --------------------------------------------------------------------------------------------------
def test_the_loaded_tables_cover_both_geometries_and_every_load(result):
    from vsmlab.report import REPORT_LOADS
    loaded = result.loaded
    assert loaded.resolution == RES  # the smaller of --resolution and the loaded default
    assert loaded.loads == ((0.0, 0.0),) + REPORT_LOADS
    for f in loaded.loads:
        for g in ("A", "B"):
            tab = loaded.tables[f][g]
            assert tab.load == f and tab.preload_space == "consistent"
            assert len(tab.rows) == 40
    # without a load the recomputed row equals the consistent Table 1 at the same resolution
    unloaded = vsmlab.stiffness_table(r=0.5, l=0.25, e=0.5, resolution=RES)
    for a, b in zip(unloaded.rows, loaded.tables[(0.0, 0.0)]["A"].rows):
        assert a.wssm == pytest.approx(b.wssm, abs=1e-12)
    # a load changes the VIA designs' sv (their SEA-free preload cannot absorb it)
    assert loaded.tables[(0.0, -5.0)]["A"].cell("R^2RR+R^RR", (1, 1)).wssm != pytest.approx(
        loaded.tables[(0.0, 0.0)]["A"].cell("R^2RR+R^RR", (1, 1)).wssm, abs=1e-3)


def test_the_report_has_the_loaded_section_with_its_columns(result):
    md = result.markdown.read_text()
    html = result.html.read_text()
    assert "## Table 1 under a load" in md and "Table 1 under a load" in html
    for g in ("A", "B"):
        assert f"### Under a load, geometry {g}" in md
    section = md.split("## Table 1 under a load")[1].split("\n## ")[0]
    assert "| (0, -5) |" in section and "| (5, 0) |" in section and "| none |" in section
    assert "infeasible" in html and "gap" in html
    # in HTML a load never wraps in its narrow column (no-break spaces); Markdown keeps a plain space
    assert '<td class="l">(0,\u00a0-5)</td>' in html and '<td class="l">(5,\u00a00)</td>' in html
    assert '<td class="l">(0, -5)</td>' not in html
    assert "\u00a0" not in section
    assert f"sv_maps_{SV_MAP_GEOMETRY}_load.png" in md


def test_no_loads_means_no_loaded_section(tmp_path):
    res = write_report(tmp_path, resolution=11, figure_cells=20, loads=())
    assert res.loaded is None
    assert "Table 1 under a load" not in res.markdown.read_text()


# --------------------------------------------------------------------------------------------------
# the 3-DOF section (issue 15)
# --------------------------------------------------------------------------------------------------
def test_the_3dof_section(result):
    from vsmlab.report import PLATFORM_DESIGNS, PLATFORM_ORIENTATIONS, PLATFORM_RADIUS
    pt = result.platform
    assert pt.radius == PLATFORM_RADIUS == 0.1 and pt.orientations == PLATFORM_ORIENTATIONS == (0.0, 30.0)
    assert set(pt.designs) == set(PLATFORM_DESIGNS) == {"2R^R^R", "4R^RR"}
    md = result.markdown.read_text(encoding="utf-8")
    html = result.html.read_text(encoding="utf-8")
    assert "## 3-DOF: a platform with orientation" in md and "3-DOF: a platform with orientation" in html
    section = md.split("\n## 3-DOF")[1].split("\n## ")[0]
    for g in PAPER_GEOMETRIES:
        assert f"### 3-DOF, geometry {g}" in section
        for phi in (0.0, 30.0):
            tab = pt.tables[phi][g]
            assert tab.platform == 0.1 and tab.orientation == pytest.approx(np.radians(phi))
            row = tab.cell("2R^R^R", (1, 1))
            assert f"{row.wssm:.3f}" in section
    assert "orientation_map.png" in md
    from vsmlab.report import ORIENTATION_FIGURE_RESOLUTION
    assert f"paper grid (N = {ORIENTATION_FIGURE_RESOLUTION}, cell side 0.00933;" in md  # 2 (e + r + l + a) / 300


def test_no_3dof_section_without_a_platform(tmp_path, monkeypatch):
    monkeypatch.setattr(_build, "draw_figures", lambda out, n, cells, clock, loaded=None: [])
    res = write_report(tmp_path, resolution=RES, loads=(), platform=0)
    assert res.platform is None and "3-DOF" not in res.markdown.read_text()


def test_the_first_paragraph_names_the_command_that_wrote_the_report(result):
    from vsmlab.report._build import reproduce_command
    assert reproduce_command("out", 201, 101) == "vsmlab reproduce --output out --resolution 201 --loaded-resolution 101"
    # arguments the command line cannot give: no command writes this report, the settings are named instead
    assert reproduce_command("out", 201, 201, figure_cells=60) is None
    assert reproduce_command("out", 201, 201, loads=()) is None
    assert reproduce_command("out", 201, 201, platform=0.2) is None
    assert f"(`vsmlab reproduce --resolution {RES}`)" in result.markdown.read_text()  # the fixture's figure_cells=60
