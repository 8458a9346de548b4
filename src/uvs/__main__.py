"""``python -m uvs``: the ``uvs`` command."""

import sys

from uvs.cli.main import main

sys.exit(main())
