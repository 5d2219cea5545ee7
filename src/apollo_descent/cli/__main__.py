"""``python -m apollo_descent.cli``: the same as the ``apollo-descent`` command."""

import sys

from . import main

sys.exit(main())
