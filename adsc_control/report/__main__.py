"""``python -m adsc_control.report``."""

import sys

from . import main

sys.exit(main())
