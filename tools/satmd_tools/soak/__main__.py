"""`python -m satmd_tools.soak`."""

import sys

from . import main

sys.exit(main())
