"""``python -m contourfeed`` runs the command line."""

import sys

from contourfeed.cli import main

sys.exit(main())
