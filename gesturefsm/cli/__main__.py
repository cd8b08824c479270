"""``python -m gesturefsm.cli``."""

import sys

from gesturefsm.cli import main

sys.exit(main())
