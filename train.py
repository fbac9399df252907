"""Train PPO or SAC (Stable-Baselines3) on a pneumatic_gym task: ``python train.py --help``.

A thin entry point over :mod:`pneumatic_gym.rl.train` (the same command as ``pneumatic-gym train``
for an installed wheel)."""

from pneumatic_gym.rl.train import main

if __name__ == "__main__":
    main()
