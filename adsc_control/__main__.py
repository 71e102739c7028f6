"""``python -m adsc_control``: the command line."""

import sys

from .cli import main

sys.exit(main())
