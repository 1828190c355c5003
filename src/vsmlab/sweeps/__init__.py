"""Design sweeps: ``wssm`` and workspace area over grids of geometries ``(r, l, e)``, on Dask or serially.

Dask (the ``sweep`` extra) is imported only when a sweep runs on a cluster; ``scheduler="serial"`` needs none.
"""

from ..io import CSV_COLUMNS, SweepRow, read_sweep_csv
from ..model import scaled_mechanism
from ._runner import TIE, SweepResult, pareto_front, sweep

# SweepRow, read_sweep_csv, CSV_COLUMNS (vsmlab.io) and scaled_mechanism (vsmlab.model) are re-exported here,
# where they were before the layering, for code that imports them from vsmlab.sweeps.
__all__ = ["sweep", "SweepResult", "pareto_front", "TIE", "SweepRow", "read_sweep_csv", "CSV_COLUMNS",
           "scaled_mechanism"]
