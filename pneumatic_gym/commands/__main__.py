"""``python -m pneumatic_gym.commands COMMAND ...`` = the ``pneumatic-gym`` console script."""

from . import main

raise SystemExit(main())
