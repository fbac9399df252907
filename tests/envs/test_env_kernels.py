"""The env's kernels: the reward law against its documented formula, and the whole step
(sensor models, observation, reward) compiled and as plain Python (NUMBA_DISABLE_JIT=1)."""

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pneumatic_gym.envs.rewards import reward_terms

ROLLOUT = """
import hashlib, gymnasium as gym, numpy as np, pneumatic_gym  # noqa: F401
h = hashlib.sha256()
for env_id in ("ServoPneumatic-v0", "ServoPneumaticForce-v0"):
    # every sensor model and privileged value on, so each branch of the kernels runs
    env = gym.make(env_id, include_privileged=True, include_temperatures=True, include_spools=True,
                   tracking_kernel_weight=0.3, air_weight=0.2,
                   ranges={"position_resolution_m": [1e-5, 1e-5], "pressure_lag_s": [2e-3, 2e-3]})
    obs, _ = env.reset(seed=3)
    h.update(obs.tobytes())
    for k in range(12):
        obs, r, *_, info = env.step(np.array([0.9 * np.sin(k), -0.6], np.float32))
        h.update(obs.tobytes() + np.array([r, *info["reward_terms"].values()]).tobytes())
print(h.hexdigest())
"""


@pytest.mark.parametrize("b", [0.0, 0.4])
def test_reward_terms_follow_the_documented_law(b):
    rng = np.random.default_rng(1)
    for e, da1, da2, m_air in rng.uniform(-0.2, 0.2, (20, 4)):
        m_air = abs(m_air) * 1e-6
        got = reward_terms(e, da1, da2, m_air, 1.5, b, 0.002, 0.17, 0.01, 0.3, 1e-7)
        tracking = 1.5 * ((1 - b) * max(0.0, 1 - abs(e) / 0.17) + b * math.exp(-abs(e) / 0.002))
        rate = -0.01 * (da1**2 + da2**2) / 2
        air = -0.3 * m_air / 1e-7
        assert got == pytest.approx((tracking, rate, air, tracking + rate + air), rel=1e-12, abs=1e-15)
        assert got[3] == got[0] + got[1] + got[2]  # the reward is exactly the sum of its terms


def _rollout_digest(**env_vars) -> str:
    root = Path(__file__).parents[2]
    env = dict(os.environ, PYTHONPATH=str(root), **env_vars)
    res = subprocess.run(
        [sys.executable, "-W", "ignore", "-c", ROLLOUT], env=env, capture_output=True, text=True, timeout=240
    )
    assert res.returncode == 0, res.stderr[-3000:]
    return res.stdout.split()[-1]


def test_env_step_is_the_same_compiled_and_as_plain_python():
    assert _rollout_digest(NUMBA_DISABLE_JIT="1") == _rollout_digest(NUMBA_DISABLE_JIT="0")
