"""The reproduction report: Table 1, the paper's conclusions checked, figures; Markdown and HTML.
"""

from ._report import (ReportResult, Conclusion, Difference, NetForce, write_report, prepare_output_dir, paper_table1, compare_tables, check_conclusions, paper_preload_net_force, DIFF_THRESHOLD, PAPER_SOURCE, OURS_CONSISTENT, OURS_PAPER, PAPER_PROVENANCE, SV_MAP_GEOMETRY)

__all__ = ['ReportResult', 'Conclusion', 'Difference', 'NetForce', 'write_report', 'prepare_output_dir', 'paper_table1', 'compare_tables', 'check_conclusions', 'paper_preload_net_force', 'DIFF_THRESHOLD', 'PAPER_SOURCE', 'OURS_CONSISTENT', 'OURS_PAPER', 'PAPER_PROVENANCE', 'SV_MAP_GEOMETRY']
