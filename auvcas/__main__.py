"""``python -m auvcas`` runs the command-line front."""

import sys

from auvcas.cli import main

sys.exit(main())
