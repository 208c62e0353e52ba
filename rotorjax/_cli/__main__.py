"""``python -m rotorjax._cli``: the `rotorjax` command."""

import sys

from . import main

sys.exit(main())
