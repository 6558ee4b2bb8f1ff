"""``python -m keyposes``: the same as the ``keyposes`` command."""

import sys

from keyposes.cli import main

if __name__ == "__main__":
    sys.exit(main())
