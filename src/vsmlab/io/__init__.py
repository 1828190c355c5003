"""Files: mechanism TOML, spring CSV, and atomic writes.
"""

from ._atomic import (atomic_write)
from ._files import (load_mechanism, dump_mechanism, mechanism_to_toml, mechanism_from_dict, load_spring_csv, read_spring_csv, write_spring_csv)

__all__ = ['atomic_write', 'load_mechanism', 'dump_mechanism', 'mechanism_to_toml', 'mechanism_from_dict', 'load_spring_csv', 'read_spring_csv', 'write_spring_csv']
