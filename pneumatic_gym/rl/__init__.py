"""The training library (``pip install pneumatic_gym[rl]``): Stable-Baselines3 PPO and SAC on the
envs, residual RL on a classical baseline, an asymmetric actor-critic, critic burn-in, sweeps and
hyperparameter search (Ray), run folders with atomic checkpoints, and the loaders that turn a run
folder or an SB3 ``.zip`` into a benchmark agent.

* :mod:`.train`: the ``train.py`` / ``pneumatic-gym train`` command (``Args``, :func:`~.train.run`);
* :mod:`.training`: one run (envs, model, callbacks, checkpoints); :mod:`.config`: the
  hyperparameter files (``configs/<algo>.yml``, shipped in the wheel);
* :mod:`.residual`, :mod:`.asymmetric`, :mod:`.burn_in`: the training options; :mod:`.dagger`:
  the oracle distilled into a residual policy by DAgger;
* :mod:`.sweep`, :mod:`.hpsearch`: several trials; :mod:`.loading`: load a trained agent.

Nothing is imported here, so ``import pneumatic_gym.rl`` costs nothing without torch.
"""
