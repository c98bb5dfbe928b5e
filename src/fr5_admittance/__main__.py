"""``python -m fr5_admittance`` runs the command line."""

import sys

from .cli import main

sys.exit(main())
