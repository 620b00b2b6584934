"""``python -m glovla.cli ...`` = ``glovla ...``."""

import sys

from glovla.cli import main

sys.exit(main())
