"""Critic burn-in (Silver et al. 2018, "Residual policy learning"): the updates on the data of
the first ``critic_burn_in`` env steps of a run train only the critic; the actor stays as
initialized.

Why: a residual policy starts as its baseline (its output is near zero at initialization),
but PPO's first updates are driven by a critic that has not yet learned the return (its
explained variance starts below 0), and on validation episodes the shipped residual PPO's
own training return is below the cascade's (1468 at 8 M steps against 1523). Freezing the
actor until the critic fits lets the first policy updates start from the baseline with
informative advantages. Measured (docs/experiment-log.md): 1 M steps of burn-in did not lift the
residual PPO, so the shipped config leaves it off.
"""

from __future__ import annotations


def actor_parameters(model) -> list:
    """The parameters that shape the actions of an SB3 PPO or SAC model (not the critic's)."""
    pol = model.policy
    if hasattr(pol, "actor"):  # SAC (and TD3-like policies)
        return list(pol.actor.parameters())
    params = [*pol.action_net.parameters(), *pol.mlp_extractor.policy_net.parameters()]
    if getattr(pol, "log_std", None) is not None:
        params.append(pol.log_std)
    if not pol.share_features_extractor:
        params += list(pol.pi_features_extractor.parameters())
    return params


def burn_in_callback(n_steps: int):
    """An SB3 callback that freezes the actor until the run has taken ``n_steps`` env steps
    (a resumed run past them is not frozen)."""
    from stable_baselines3.common.callbacks import BaseCallback

    class CriticBurnIn(BaseCallback):
        def __init__(self):
            super().__init__()
            self.frozen = False

        def _set(self, frozen: bool) -> None:
            for p in actor_parameters(self.model):
                p.requires_grad_(not frozen)
            self.frozen = frozen

        def _on_training_start(self) -> None:
            if self.num_timesteps < n_steps:
                self._set(True)

        def _on_step(self) -> bool:  # every env step, inside PPO's rollouts and between SAC's updates
            if self.frozen and self.num_timesteps > n_steps:
                self._set(False)
            return True

        def _on_training_end(self) -> None:
            if self.frozen:
                self._set(False)

    return CriticBurnIn()
