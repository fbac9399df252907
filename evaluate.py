"""Benchmark agents on the fixed suite against the classical baselines: ``python evaluate.py --help``.

A thin entry point over :mod:`pneumatic_gym.commands.evaluate` (the same command as
``pneumatic-gym evaluate`` for an installed wheel)."""

from pneumatic_gym.commands.evaluate import main

if __name__ == "__main__":
    main()
