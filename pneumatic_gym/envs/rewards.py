"""Reward definition and its one kernel, :func:`reward_terms` (called by
:func:`pneumatic_gym.envs.kernels.post_step` for every row).

Per control step, from the *true* state (not the noisy measurement)::

    e        = ref - y                        y = rod position x [m] or contact force [N]
    tracking = w_track * ((1 - b) max(0, 1 - |e| / e_max) + b exp(-|e| / e_k))   in [0, w_track]
    rate     = -w_rate * ((a1 - a1') ** 2 + (a2 - a2') ** 2) / 2   a, a' = this, last action in [-1, 1]
    air      = -w_air * m_air / (mdot_ref * control_dt_s)    m_air = supply air drawn this step [kg]
    reward   = tracking + rate + air                         (exactly; a test checks it)

``e_max`` is the usable stroke (position) or the top of the force range (force), so the
tracking term is an L1 error with a constant slope and is never negative: an early end
forfeits reward, so no termination penalty is needed and none exists. The optional sharp
kernel (weight b = ``tracking_kernel_weight``, width e_k = ``tracking_kernel_scale``, in the
task's unit) keeps the reward informative at the millimetre (or sub-newton) scale, where the
linear term is almost flat; b = 0 (the default) is the linear term alone, bit for bit. The
previous action at reset is 0 (valves closed).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..jit import njit_inline

AIR_REFERENCE_FLOW_KG_PER_S = 1e-4
"""mdot_ref: about one fully open ø10-cylinder valve at 6 bar gauge, so the air term is O(w_air)."""


_WEIGHT_KWARGS = {
    "tracking": "tracking_weight",
    "action_rate": "action_rate_weight",
    "air": "air_weight",
    "kernel": "tracking_kernel_weight",
}
"""RewardWeights field -> the env argument that sets it (what an error names)."""


@dataclass(frozen=True)
class RewardWeights:
    """Weights of the reward terms (dimensionless)."""

    tracking: float = 1.0
    action_rate: float = 0.01
    air: float = 0.0
    kernel: float = 0.0
    """share b of the tracking weight on the sharp kernel exp(-|e| / kernel_scale), in [0, 1]"""
    kernel_scale: float = 0.002
    """width e_k of the sharp kernel, in the task's unit (m or N)"""

    def __post_init__(self) -> None:
        for name, kwarg in _WEIGHT_KWARGS.items():
            v = getattr(self, name)
            if (
                isinstance(v, (bool, np.bool_))
                or not isinstance(v, (int, float, np.integer, np.floating))
                or not math.isfinite(v)
                or v < 0
            ):
                raise ValueError(f"{kwarg} = {v!r}: need a finite number >= 0")
        if self.kernel > 1:
            raise ValueError(f"tracking_kernel_weight = {self.kernel!r}: valid [0, 1]")
        v = self.kernel_scale
        if (
            isinstance(v, (bool, np.bool_))
            or not isinstance(v, (int, float, np.integer, np.floating))
            or not math.isfinite(v)
            or v <= 0
        ):
            raise ValueError(f"tracking_kernel_scale = {v!r}: need a finite number > 0 (m or N)")


TERM_NAMES = ("tracking", "action_rate", "air")


@njit_inline
def reward_terms(e, da1, da2, m_air, w_track, b, e_k, e_max, w_rate, w_air, air_ref_kg):
    """(tracking, rate, air, reward) of one control step: the law in this module's docstring.

    ``e`` = ref - y (true), ``da1``, ``da2`` = a - a' (clipped actions), ``m_air`` [kg] the
    supply air of this step, ``air_ref_kg`` = mdot_ref * control_dt_s; ``shape`` is the
    bracket of the tracking term. The operation order is the fingerprinted one: regrouping
    a sum or product changes the last bits of the reward.
    """
    linear = max(0.0, 1.0 - abs(e) / e_max)
    # the sharp kernel is off by default (b = 0): then the shape is exactly the linear term
    shape = (1.0 - b) * linear + b * np.exp(-abs(e) / e_k) if b > 0.0 else linear
    tracking = w_track * shape
    rate = -w_rate * 0.5 * (da1 * da1 + da2 * da2)
    air = -w_air * m_air / air_ref_kg
    return tracking, rate, air, tracking + rate + air
