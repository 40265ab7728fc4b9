"""``python -m common.cli``: the same as the ``hri`` command."""

import sys

from common.cli import main

sys.exit(main())
