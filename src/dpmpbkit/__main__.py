"""``python -m dpmpbkit``: the command line (:mod:`dpmpbkit.cli`)."""

import sys

from .cli import main

sys.exit(main())
