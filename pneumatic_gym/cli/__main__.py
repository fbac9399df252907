"""``python -m pneumatic_gym.cli COMMAND ...``: the ``pneumatic-gym`` console script without installing it."""

from . import main

raise SystemExit(main())
