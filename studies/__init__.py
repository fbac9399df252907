"""Research studies behind the published numbers (not part of the wheel, run from a checkout as
``python -m studies.NAME --help``): the paper calibration (``calibrate``, ``space``, ``preset_io``,
``tradeoff``), held-out analyses of tuned gains (``heldout``), the full-drive reach bound
(``reach_bound``), per-seed tables (``seed_table``) and steady state by hold segment
(``ss_by_segment``). Users run the commands of :mod:`pneumatic_gym.cli`; these explain how the
shipped gains, preset and policies were chosen."""
