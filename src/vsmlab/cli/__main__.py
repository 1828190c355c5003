"""``python -m vsmlab.cli``: the same as the ``vsmlab`` command."""

import sys

from ._main import main

sys.exit(main())
