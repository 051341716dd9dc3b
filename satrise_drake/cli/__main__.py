"""``python -m satrise_drake.cli``: the ``satrise-drake`` command."""

import sys

from satrise_drake.cli import main

sys.exit(main())
