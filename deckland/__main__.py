"""``python -m deckland``: the same as the ``deckland`` command."""

import sys

from deckland.cli import main

sys.exit(main())
