"""Classical controllers of the benchmark, with their tuned gains (shipped in the wheel) and the
shared tuner.

* :mod:`.pid`: a PID with antagonistic valves and dead-band compensation;
* :mod:`.cascade`: the cascaded pressure-feedback controller (its law in :mod:`.cascade_kernel`);
* :mod:`.baselines`: the registry (``BASELINES``, :func:`load_baseline`), gains in ``gains/<name>.json``;
* :mod:`.tune`: the tuner on the training distribution (``pneumatic-gym tune --controller NAME``).

Every controller has SB3's ``predict(obs, state, episode_start, deterministic)``::

    import gymnasium as gym
    from pneumatic_gym.control import load_baseline

    cascade = load_baseline("cascade", "ServoPneumatic-v0").agent
    env = gym.make("ServoPneumatic-v0")
    obs, _ = env.reset(seed=0)
    action, _ = cascade.predict(obs[None], episode_start=[True])  # batched, like SB3
"""

from __future__ import annotations

from .baselines import BASELINES, GAINS_DIR, Baseline, available, get, load_baseline

__all__ = ["BASELINES", "GAINS_DIR", "Baseline", "available", "get", "load_baseline"]
