"""``python -m trailersim``: the same as the ``trailersim`` command."""

import sys

from trailersim.cli import main

sys.exit(main())
