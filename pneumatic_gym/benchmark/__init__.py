"""The controller benchmark: a fixed, versioned suite of held-out scenarios, episode rollouts,
the metrics, aggregates and reports, figures and robustness maps.

Score any agent with Stable-Baselines3's ``predict(obs, state, episode_start, deterministic)``
(a classical baseline of :mod:`pneumatic_gym.control`, an SB3 model, your own object) against
the classical baselines::

    from pneumatic_gym.benchmark import compare
    from pneumatic_gym.control import load_baseline

    env_id = "ServoPneumatic-v0"
    result = compare({"mine": my_agent, "cascade": load_baseline("cascade", env_id).agent}, env_id)
    print(result["aggregate"]["mine"]["normalized_to_strongest"])  # ratios to the best baseline

Layering: this package depends on the env and the simulator only; the controllers
(:mod:`pneumatic_gym.control`) and the training library (:mod:`pneumatic_gym.rl`) build on it.
"""

from __future__ import annotations

from .rollout import Episode, kinds_in_turn, rollout
from .scoring import compare, run_benchmark, score, summarize
from .suite import SUITE_SEED, SUITE_VERSION, Scenario, build_suite

__all__ = [
    "SUITE_SEED",
    "SUITE_VERSION",
    "Episode",
    "Scenario",
    "build_suite",
    "compare",
    "kinds_in_turn",
    "rollout",
    "run_benchmark",
    "score",
    "summarize",
]
