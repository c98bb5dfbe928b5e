"""``python -m fr5_admittance`` runs the command line."""

import sys

from ._entry import main

sys.exit(main())
