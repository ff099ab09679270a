"""`python -m satmd_tools.bench`."""

import sys

from . import main

sys.exit(main())
