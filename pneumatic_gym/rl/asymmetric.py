"""An asymmetric actor-critic for PPO (Pinto et al. 2018, "Asymmetric actor critic for
image-based robot learning"): the critic also reads the privileged observation entries (the
randomized plant parameters and latency, ``include_privileged=True``), the actor does not.

Why: the return of an episode depends mostly on the plant drawn for it (its load, friction,
leakage), which the actor cannot see and need not see. A critic blind to it explains little
of the return, so the advantages that drive the policy gradient are mostly that plant noise.
A critic that reads the plant removes it, and the policy stays deployable: its actions
depend on the ordinary observation only (the privileged entries are zeroed before the
actor's network, so any value there, zeros on a real rig included, gives the same action).

The env appends the privileged entries at the end of the observation (servo_env.py), so the
policy masks the last ``n_privileged`` entries; ``config: policy: AsymmetricMlpPolicy`` and
train.py fills in ``n_privileged`` from the env.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import torch as th
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor

POLICY_NAME = "AsymmetricMlpPolicy"
"""The config's ``policy`` value that selects :class:`AsymmetricActorCriticPolicy`."""


class MaskedFlatten(BaseFeaturesExtractor):
    """The flat observation with its last ``n_masked`` entries set to zero."""

    keep: th.Tensor

    def __init__(self, observation_space: gym.Space, n_masked: int):
        n = int(np.prod(observation_space.shape or (0,)))
        if not 0 < n_masked < n:
            raise ValueError(f"n_privileged = {n_masked}: valid 1 .. {n - 1} for an observation of {n} entries")
        super().__init__(observation_space, n)
        keep = th.ones(n)
        keep[n - n_masked :] = 0.0
        self.register_buffer("keep", keep)

    def forward(self, observations: th.Tensor) -> th.Tensor:
        return th.flatten(observations, start_dim=1) * self.keep


class AsymmetricActorCriticPolicy(ActorCriticPolicy):
    """SB3's MlpPolicy with separate feature extractors: the actor's masks the privileged
    entries (:class:`MaskedFlatten`), the critic's reads all of them."""

    def __init__(self, *args, n_privileged: int = 0, **kwargs):
        self.n_privileged = int(n_privileged)
        kwargs["share_features_extractor"] = False
        super().__init__(*args, **kwargs)

    def make_features_extractor(self) -> BaseFeaturesExtractor:
        # SB3 calls this for the actor's extractor first, then for the critic's
        if getattr(self, "_actor_built", False):
            return super().make_features_extractor()
        self._actor_built = True
        return MaskedFlatten(self.observation_space, self.n_privileged)

    def _get_constructor_parameters(self) -> dict:
        return {**super()._get_constructor_parameters(), "n_privileged": self.n_privileged}


def resolve(hp: dict, env_id: str) -> tuple[object, dict]:
    """(policy, extra policy_kwargs) for the algorithm: for :data:`POLICY_NAME` the class and
    ``n_privileged`` (from the training env's observation), else the config's name and {}."""
    policy = hp.get("policy", "MlpPolicy")
    if policy != POLICY_NAME:
        return policy, {}
    return AsymmetricActorCriticPolicy, {"n_privileged": n_privileged(env_id, hp.get("env_kwargs") or {})}


def n_privileged(env_id: str, env_kwargs: dict) -> int:
    """How many privileged entries the env of these kwargs appends (ValueError without any)."""
    import pneumatic_gym  # noqa: F401  (registers the ids)

    if not env_kwargs.get("include_privileged"):
        raise ValueError(f"policy {POLICY_NAME} needs env_kwargs.include_privileged: true (the critic's inputs)")
    env = gym.make(env_id, **env_kwargs)
    try:
        return len(env.unwrapped.spec_task.privileged_names())  # type: ignore[attr-defined]
    finally:
        env.close()


def pad_privileged(model, observation: np.ndarray) -> np.ndarray:
    """``observation`` for ``model``: an asymmetric policy read on an env without privileged
    entries (the benchmark's, a rig) gets zeros in their place, which its actor never reads;
    any other model or observation passes as it is."""
    n = getattr(getattr(model, "policy", None), "n_privileged", 0)
    obs = np.asarray(observation)
    if not n or obs.shape[-1] != int(model.observation_space.shape[0]) - n:
        return observation
    return np.concatenate([obs, np.zeros((*obs.shape[:-1], n), dtype=obs.dtype)], axis=-1)
