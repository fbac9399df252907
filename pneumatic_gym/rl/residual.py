"""Residual RL: a learned correction on top of a classical baseline (Johannink et al. 2019,
"Residual reinforcement learning for robot control"; Silver et al. 2018).

The env receives ``clip(a_base + scale * a_policy, -1, 1)``: the baseline (here the tuned
cascade) supplies the structure a servopneumatic expert would build, the policy learns what
the nominal-model controller gets wrong on the randomized plants. The baseline's gains are
copied into the run's config at the start of training, so a later re-tuning of the baseline
does not change a trained residual policy.

An optional *gate* gives the policy more authority where the baseline is weakest: while the
tracking error |r - y| exceeds ``gate`` (task units: m or N) the scale is ``gate_scale``
instead of ``scale`` (with ``gate_scale`` 1 the policy can overrule a saturated baseline on
acquisitions and large jumps, and near the reference it stays a small correction). The gate
is a function of the observation (its ``error`` entry), so the policy knows which regime it is in.

``hold_steps`` k > 1 runs the policy at a k times lower rate than the baseline: the policy's
correction is held for k control steps while the baseline acts on every one (a training
step is then k env steps, its reward their sum), which gives each decision a visible effect
and the discount a k times longer horizon.
"""

from __future__ import annotations

import numpy as np


def base_policy(env, base: str, gains: dict):
    """The baseline controller ``base`` (pneumatic_gym/control/baselines.py) with these gains, for ``env``."""
    from ..control.baselines import get

    b = get(base)
    return b.policy(env, b.gains_type()(**gains))


FINGERPRINT_EPISODES = (("step", 0), ("sine", 1))
"""(reference kind, reset seed) of the randomized episodes that fingerprint a baseline."""


def wrap_residual(policy, residual: dict, env_id: str, nominal=None) -> ResidualAgent:
    """``policy`` (predicting normalized actions) on top of the baseline of a run's ``residual``
    config section (``base``, frozen ``gains``, ``scale``), as evaluate.py runs it; the baseline
    is built for the nominal plant ``nominal`` (ActuatorParams or its dict; None: the paper
    preset), as training builds it from the training envs' nominal."""
    return ResidualAgent(nominal_base(env_id, residual["base"], residual["gains"], nominal), policy, *mix_of(residual))


def nominal_base(env_id: str, base: str, gains: dict, nominal=None):
    """The baseline ``base`` with ``gains`` built for the nominal plant ``nominal`` (a preset
    name, ActuatorParams or its dict; None: the paper preset), as a residual runs on it."""
    import gymnasium as gym

    env = gym.make(env_id, randomize=False, **({} if nominal is None else {"nominal_params": nominal}))
    try:
        return base_policy(env, base, gains)
    finally:
        env.close()


def mix_of(residual: dict) -> tuple[float, tuple[float, float] | None, int]:
    """(scale, gate, hold) of a residual config section: how training and evaluation mix the
    policy's output into the baseline's."""
    return float(residual.get("scale", 1.0)), gate_of(residual), hold_of(residual)


def hold_of(residual: dict) -> int:
    """Control steps the policy holds its correction for (``hold_steps``, default 1)."""
    return int(residual.get("hold_steps", 1))


def gate_of(residual: dict) -> tuple[float, float] | None:
    """(gate, gate_scale) of a residual config section, or None without a gate."""
    if residual.get("gate") is None:
        return None
    return float(residual["gate"]), float(residual.get("gate_scale", 1.0))


def scales(base_agent, observation, scale: float, gate: tuple[float, float] | None):
    """The residual's scale per env: ``scale``, or ``gate_scale`` where |error| > ``gate``
    (read from the observation through the baseline's layout: shape [n, 1]); a float without a gate."""
    if gate is None:
        return scale
    layout, obs_scale = getattr(base_agent, "layout", None), getattr(base_agent, "scale", None)
    if not layout or "error" not in layout or obs_scale is None:
        raise ValueError("residual.gate needs a baseline that reads the observation's 'error' entry (cascade)")
    obs = np.atleast_2d(np.asarray(observation, dtype=np.float64))
    err = obs[:, layout["error"]].reshape(len(obs), -1)[:, 0] * obs_scale["error"]
    return np.where(np.abs(err) > gate[0], gate[1], scale)[:, None]


def freeze_base(residual: dict, env_id: str) -> dict:
    """The ``residual`` config section with the baseline frozen into it: its tuned gains (if
    not given) and the hash of its behaviour (:func:`base_fingerprint`), as a run records them."""
    res = dict(residual)
    if "gains" not in res:
        from pneumatic_gym.control.baselines import get

        res["gains"] = get(res["base"]).entry(env_id)["gains"]
    if "base_fingerprint" not in res:
        res["base_fingerprint"] = base_fingerprint(env_id, res["base"], res["gains"])
    return res


def base_fingerprint(env_id: str, base: str, gains: dict, n_steps: int = 300) -> str:
    """sha256 (16 hex digits) of the baseline's actions, at full precision, over fixed seeded
    episodes of the baseline's training distribution (``cascade_rig``'s: the rig plants): the
    gains frozen into a residual run do not freeze the baseline's *code*; this does (evaluate.py
    warns when it changed)."""
    import hashlib

    import gymnasium as gym

    import pneumatic_gym  # noqa: F401  (registers the ids)
    from pneumatic_gym.control.baselines import get

    h = hashlib.sha256()
    env = gym.make(env_id, **get(base).training_env_kwargs())  # the plants its gains were tuned on
    try:
        agent = base_policy(env, base, gains)
        for kind, seed in FINGERPRINT_EPISODES:
            obs, _ = env.reset(seed=seed, options={"reference": {"kind": kind}})
            start = True
            for _ in range(n_steps):
                a, _ = agent.predict(obs[None], episode_start=np.array([start]))
                start = False
                h.update(np.ascontiguousarray(a, dtype=np.float32).tobytes())
                obs, _, term, trunc, _ = env.step(a[0])
                if term or trunc:
                    break
    finally:
        env.close()
    return h.hexdigest()[:16]


def combine(base_action: np.ndarray, residual: np.ndarray, scale) -> np.ndarray:
    """The applied action: base + scale * residual, clipped to the action box [-1, 1] (scale: a
    float, or one per env of shape [n, 1])."""
    sc = np.asarray(scale, dtype=np.float32)
    return np.clip(np.asarray(base_action, dtype=np.float32) + sc * np.asarray(residual, np.float32), -1.0, 1.0).astype(
        np.float32
    )


def residual_vec_env(
    venv, base: str, gains: dict, scale: float, gate: tuple[float, float] | None = None, hold: int = 1
):
    """An SB3 VecEnv whose actions are residuals on the baseline's action (wraps the raw,
    un-normalized VecEnv: the baseline reads SI observations); ``gate``: see :func:`gate_of`;
    ``hold``: one step of this VecEnv is ``hold`` steps of ``venv`` with the residual held
    (rewards summed; an env whose episode ends inside gets no residual for the rest of it)."""
    from stable_baselines3.common.vec_env import VecEnvWrapper

    class ResidualVecEnv(VecEnvWrapper):
        def __init__(self):
            super().__init__(venv)
            self.base = base_policy(venv, base, gains)
            self.obs = None
            self.starts = np.ones(venv.num_envs, dtype=bool)
            self.residual = np.zeros((venv.num_envs, 2), dtype=np.float32)

        def reset(self):
            self.obs = self.venv.reset()
            self.starts[:] = True
            return self.obs

        def _step(self, residual):
            a_base, _ = self.base.predict(self.obs, episode_start=self.starts)
            self.venv.step_async(combine(a_base, residual, scales(self.base, self.obs, scale, gate)))
            obs, rew, dones, infos = self.venv.step_wait()
            self.obs, self.starts = obs, np.asarray(dones, dtype=bool).copy()
            return obs, rew, dones, infos

        def step_async(self, actions):
            self.residual = np.asarray(actions, dtype=np.float32).reshape(self.num_envs, -1)

        def step_wait(self):
            if hold == 1:
                return self._step(self.residual)
            total = np.zeros(self.num_envs, dtype=np.float32)
            ended = np.zeros(self.num_envs, dtype=bool)
            out_infos: list = [None] * self.num_envs
            for _ in range(hold):
                obs, rew, dones, infos = self._step(np.where(ended[:, None], 0.0, self.residual))
                for i in np.flatnonzero(~ended):
                    total[i] += rew[i]
                    out_infos[i] = infos[i]  # an episode's last info (terminal_observation) stays
                ended |= np.asarray(dones, dtype=bool)
            return obs, total, ended, out_infos

    return ResidualVecEnv()


class ResidualAgent:
    """Evaluation side: ``predict`` = baseline + scale x the (normalized-observation) policy,
    the policy's correction held for ``hold`` steps (counted from each env's episode start)."""

    def __init__(self, base_agent, policy_agent, scale: float, gate: tuple[float, float] | None = None, hold: int = 1):
        self.base, self.policy, self.scale, self.gate = base_agent, policy_agent, float(scale), gate
        self.hold, self.count, self.held = int(hold), np.zeros(0, dtype=np.int64), np.zeros((0, 0), np.float32)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        a_base, _ = self.base.predict(observation, episode_start=episode_start)
        mix = scales(self.base, observation, self.scale, self.gate)
        if self.hold == 1:
            res, _ = self.policy.predict(observation, state, episode_start, deterministic)
            return combine(a_base, res, mix), None
        n = len(np.atleast_2d(observation))
        res, _ = self.policy.predict(observation, state, episode_start, deterministic)
        res = np.asarray(res, dtype=np.float32).reshape(n, -1)
        if self.held.shape != res.shape:  # a new batch size: every env starts a hold
            self.count, self.held = np.zeros(n, dtype=np.int64), np.zeros_like(res)
        if episode_start is not None:
            self.count[np.asarray(episode_start, dtype=bool).reshape(-1)] = 0
        due = self.count % self.hold == 0
        self.held[due] = res[due]
        self.count += 1
        return combine(a_base, self.held, mix), None
