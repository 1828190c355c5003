"""Files: mechanism TOML, spring CSV, sweep CSV, map data, and atomic writes.
"""

from ._atomic import atomic_group, atomic_write, check_writable
from ._mechanism_toml import dump_mechanism, load_mechanism, mechanism_from_dict, mechanism_to_toml
from ._spring_csv import fit_spring_csv, load_spring_csv, read_spring_csv, write_spring_csv
from ._sweep_csv import CSV_COLUMNS, SweepRow, geometry_text, open_sweep_output, read_sweep_csv, write_sweep_csv
from ._paths import check_extension
from ._map_data import (DATA_FORMATS, STIFFNESS_COLUMNS, PLATFORM_COLUMNS, CERTIFICATE_COLUMNS, ORIENTATION_COLUMNS, float_text, grid_text, map_data_format,
                        write_map_data, write_orientation_data)

__all__ = ['atomic_write', 'atomic_group', 'check_writable', 'check_extension', 'load_mechanism', 'dump_mechanism', 'mechanism_to_toml', 'mechanism_from_dict', 'load_spring_csv', 'fit_spring_csv', 'read_spring_csv', 'write_spring_csv', 'CSV_COLUMNS', 'SweepRow', 'geometry_text', 'open_sweep_output', 'read_sweep_csv', 'write_sweep_csv', 'DATA_FORMATS', 'STIFFNESS_COLUMNS', 'PLATFORM_COLUMNS', 'CERTIFICATE_COLUMNS', 'float_text', 'grid_text', 'map_data_format', 'write_map_data', 'ORIENTATION_COLUMNS', 'write_orientation_data']
