"""``python -m lazyveh_ctrl``: the command-line interface."""

import sys

from .cli import main

sys.exit(main())
