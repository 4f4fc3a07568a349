"""``python -m youbotsim``: the command line."""

import sys

from youbotsim.cli import main

sys.exit(main())
