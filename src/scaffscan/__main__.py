"""``python -m scaffscan``."""

import sys

from scaffscan.cli import main

sys.exit(main())
