"""Design sweeps over (r, l, e) on Dask or serially.
"""

from ._sweep import (SweepRow, SweepResult, sweep, scaled_mechanism, read_sweep_csv, plot_sweep, save_figure, pareto_front, CSV_COLUMNS)

__all__ = ['SweepRow', 'SweepResult', 'sweep', 'scaled_mechanism', 'read_sweep_csv', 'plot_sweep', 'save_figure', 'pareto_front', 'CSV_COLUMNS']
