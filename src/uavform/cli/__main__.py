"""``python -m uavform.cli``: the same entry point as the ``uavform`` command."""

import sys

from uavform.cli import main

sys.exit(main())
