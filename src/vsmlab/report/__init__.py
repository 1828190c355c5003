"""The reproduction report: Table 1, the paper's conclusions checked, figures; Markdown and HTML.

Modules: ``_build`` (:func:`write_report`: compute, draw, write), ``_document`` (:func:`build_document`: the
report as one tree of sections), ``_render`` (:func:`render_markdown`, :func:`render_html`: that one tree
through the Jinja2 templates of ``templates/``).  The comparison with the paper is analysis and lives in
:mod:`vsmlab.analysis`; its names are re-exported here for backward compatibility.
"""

from ..analysis import (DIFF_THRESHOLD, OURS_CONSISTENT, OURS_PAPER, PAPER_PROVENANCE, PAPER_SOURCE, SAME_AREA_RTOL,
                        TWICE_TOL, VIA_LAW_TOL, VIA_SPREAD_TOL, Conclusion, Difference, NetForce, check_conclusions,
                        compare_tables, paper_preload_net_force, paper_table1)
from ._build import LOADED_RESOLUTION, REPORT_LOADS, tables_under_load_resolution, SV_MAP_GEOMETRY, ReportResult, prepare_output_dir, write_report
from ._build import ORIENTATION_FIGURE_RESOLUTION, ORIENTATION_MAP, PLATFORM_DESIGNS, PLATFORM_ORIENTATIONS, PLATFORM_RADIUS
from ._document import Document, LoadedTables, PlatformTables, build_document
from ._render import render_html, render_markdown

__all__ = ['ReportResult', 'write_report', 'prepare_output_dir', 'SV_MAP_GEOMETRY', 'REPORT_LOADS', 'LOADED_RESOLUTION', 'tables_under_load_resolution',
           'PLATFORM_RADIUS', 'PLATFORM_DESIGNS', 'PLATFORM_ORIENTATIONS', 'ORIENTATION_MAP', 'ORIENTATION_FIGURE_RESOLUTION',
           'Document', 'LoadedTables', 'PlatformTables', 'build_document',
           'render_markdown', 'render_html',
           # moved to vsmlab.analysis, re-exported
           'Conclusion', 'Difference', 'NetForce', 'paper_table1', 'compare_tables', 'check_conclusions',
           'paper_preload_net_force', 'DIFF_THRESHOLD', 'PAPER_SOURCE', 'OURS_CONSISTENT', 'OURS_PAPER',
           'PAPER_PROVENANCE', 'VIA_SPREAD_TOL', 'VIA_LAW_TOL', 'TWICE_TOL', 'SAME_AREA_RTOL']
