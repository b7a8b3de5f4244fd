"""``python -m emva``: the ``emva`` command."""

import sys

from _emva_entry import main

sys.exit(main())
