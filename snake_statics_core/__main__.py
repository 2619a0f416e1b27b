"""``python -m snake_statics_core``: the ``snake-statics`` command line."""

import sys

from .cli.parser import main

if __name__ == "__main__":          # a process multiprocessing spawns imports the parent's main module: define only
    sys.exit(main())
