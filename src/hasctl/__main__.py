"""``python -m hasctl`` runs the ``hasctl`` command."""

import sys

from .cli import main

sys.exit(main())
