"""``python -m darl_reward``: the ``darl-reward`` command."""

import sys

from .cli import main

sys.exit(main())
