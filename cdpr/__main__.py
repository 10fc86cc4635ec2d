"""``python -m cdpr``: the same as the ``cdpr`` command."""

import sys

from cdpr.cli.main import main

sys.exit(main())
