"""``python -m fsjf`` is the ``fsjf`` command."""

import sys

from fsjf.cli import main

sys.exit(main())
