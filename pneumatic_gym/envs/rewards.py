"""Reward definition (computed in :func:`pneumatic_gym.envs.kernels.post_step`).

Per control step, from the *true* state (not the noisy measurement)::

    e        = ref - y                        y = rod position x [m] or contact force [N]
    tracking = w_track * max(0, 1 - |e| / e_max)             in [0, w_track]
    rate     = -w_rate * ((a1 - a1') ** 2 + (a2 - a2') ** 2) / 2   a, a' = this, last action in [-1, 1]
    air      = -w_air * m_air / (mdot_ref * control_dt_s)    m_air = supply air drawn this step [kg]
    reward   = tracking + rate + air                         (exactly; a test checks it)

``e_max`` is the usable stroke (position) or the top of the force range (force), so the
tracking term is an L1 error with a constant slope and is never negative: an early end
forfeits reward, so no termination penalty is needed and none exists. The previous action
at reset is 0 (valves closed).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

AIR_REFERENCE_FLOW_KG_PER_S = 1e-4
"""mdot_ref: about one fully open ø10-cylinder valve at 6 bar gauge, so the air term is O(w_air)."""


@dataclass(frozen=True)
class RewardWeights:
    """Weights of the reward terms (dimensionless)."""

    tracking: float = 1.0
    action_rate: float = 0.01
    air: float = 0.0

    def __post_init__(self) -> None:
        for name in ("tracking", "action_rate", "air"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
                raise ValueError(f"{name} weight = {v!r}: need a finite number >= 0")


TERM_NAMES = ("tracking", "action_rate", "air")
