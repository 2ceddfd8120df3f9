"""``python -m wksviewer``: the same as the ``wksviewer`` console script."""

import sys

from .cli import main

sys.exit(main())
