"""``python -m pneumatic_gym.paper``: see :mod:`pneumatic_gym.paper.reproduce`."""

from .reproduce import main

raise SystemExit(main())
