"""``python -m snake_statics_core``: the ``snake-statics`` command line."""

import sys

from .cli.parser import main

sys.exit(main())
