"""Native batched env: N actuators, each with its own episode draws, in ONE ``advance_batch``
call per step (``gymnasium.make_vec("ServoPneumatic-v0", num_envs=N)``).

Seeding rule: ``reset(seed=s)`` seeds sub-env i with ``s + i`` (as ``SyncVectorEnv`` does), a
list seeds each sub-env explicitly; autoresets continue each sub-env's own generator. So
sub-env i reproduces ``gym.make(id)`` reset with ``seed=s + i`` and then reset without a seed
at each episode end, bit for bit.

Autoreset: Gymnasium 1.x defaults to ``AutoresetMode.NEXT_STEP`` and so does this env
(``metadata["autoreset_mode"]``): after a sub-env ends, the next ``step`` ignores its action,
resets it and returns the first observation with reward 0 and both flags False.
``autoreset_mode="SameStep"`` resets inside the ending step instead and puts the last
observation in ``info["final_obs"]`` and its info in ``info["final_info"]`` (what the SB3
adapter uses).
"""
from __future__ import annotations

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from ..integrator import advance_batch
from . import kernels as K
from .servo_env import make_spec, reset_info, step_info
from .task import OBS_BOUND, Batch, check_options, draw_episode

INFO_KEYS = {"x_m": K.O_X, "v_m_per_s": K.O_V, "ref": K.O_REF, "error": K.O_ERR, "force_n": K.O_FORCE,
             "air_kg": K.O_AIRKG, "p1_pa": K.O_P1, "p2_pa": K.O_P2, "fault": K.O_FAULT}


class ServoPneumaticVectorEnv(VectorEnv):
    """N independent ``ServoPneumaticEnv`` episodes stepped together; same kwargs as the single env,
    plus ``num_envs``, ``max_episode_steps`` (the time limit; the registration passes it) and
    ``autoreset_mode``. Infos are dicts of arrays (one entry per sub-env) with ``_key`` masks.
    """

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 1, max_episode_steps: int | None = None,
                 autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP, parallel: bool | None = None,
                 render_mode: str | None = None, **kwargs):
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs = {num_envs!r} must be an integer >= 1")
        if max_episode_steps is not None and (not isinstance(max_episode_steps, (int, np.integer)) or max_episode_steps < 1):
            raise ValueError(f"max_episode_steps = {max_episode_steps!r} must be None or an integer >= 1")
        if render_mode is not None:
            raise ValueError("the batched env does not render; render a single env instead")
        self.autoreset_mode = AutoresetMode(autoreset_mode)
        if self.autoreset_mode == AutoresetMode.DISABLED:
            raise ValueError("autoreset_mode DISABLED is not supported; use NextStep or SameStep")
        self.metadata = {**self.metadata, "autoreset_mode": self.autoreset_mode}
        self.spec_task = make_spec(**kwargs)
        self.num_envs = int(num_envs)
        self.max_episode_steps = max_episode_steps
        self.parallel = parallel
        self.render_mode = None
        self.control_dt_s = self.spec_task.control_dt_s
        self.nominal_params = self.spec_task.nominal_params
        self._b = Batch(self.spec_task, self.num_envs, self.spec_task.history_rows())
        self.obs_layout = dict(self._b.layout)
        self.obs_scale = dict(self._b.scale)
        self.single_action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.single_observation_space = spaces.Box(-OBS_BOUND, OBS_BOUND, (self._b.nobs,), np.float32)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self._rngs = [None] * self.num_envs
        self._elapsed = np.zeros(self.num_envs, dtype=np.int64)
        self._needs_reset = np.zeros(self.num_envs, dtype=bool)
        self._kinds = [None] * self.num_envs
        self._rewards = np.zeros(self.num_envs)

    @property
    def params(self):
        """Current episode parameters of every sub-env (list of ActuatorParams)."""
        return list(self._b.params)

    def reset(self, *, seed: int | list | None = None, options: dict | None = None):
        """Reset all sub-envs; ``options`` (as for the single env) apply to every sub-env."""
        n = self.num_envs
        if seed is None:
            seeds = [None] * n
        elif isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            seeds = [int(seed) + i for i in range(n)]
        else:
            seeds = list(seed)
            if len(seeds) != n:
                raise ValueError(f"seed list has {len(seeds)} entries, num_envs = {n}")
        opts = check_options(self.spec_task, options)
        rngs = [seeding.np_random(s)[0] if (s is not None or r is None) else r for s, r in zip(seeds, self._rngs)]
        saved = [r.bit_generator.state for r in rngs]
        try:
            eps = [draw_episode(self.spec_task, r, opts) for r in rngs]
        except ValueError:
            for r, st in zip(rngs, saved):
                r.bit_generator.state = st
            raise
        self._rngs = rngs
        rows = self.spec_task.history_rows([e.params for e in eps])
        if rows != self._b.hists.shape[1]:  # every row restarts, so the ring may change size
            self._b = Batch(self.spec_task, n, rows)
        for i, ep in enumerate(eps):
            self._b.write(i, ep)
            self._kinds[i] = ep.kind
        self._elapsed[:] = 0
        self._needs_reset[:] = False
        infos = self._infos()
        infos["params"] = np.array([self._b.params[i].to_dict() for i in range(n)], dtype=object)
        infos["_params"] = np.ones(n, dtype=bool)
        return self._b.obs.copy(), infos

    def _reset_row(self, i: int) -> None:
        ep = draw_episode(self.spec_task, self._rngs[i], {})
        self._b.write(i, ep)
        self._kinds[i] = ep.kind
        self._elapsed[i] = 0

    def step(self, actions):
        b = self._b
        a = np.asarray(actions, dtype=np.float64)
        if a.shape != (self.num_envs, 2):
            raise ValueError(f"actions must have shape ({self.num_envs}, 2), got {a.shape}")
        if K.pre_step(a, b.ring, b.ints, b.currents, b.cfg) >= 0:
            raise ValueError("actions must be finite")
        advance_batch(b.states, b.hists, b.prms, b.currents, b.f_ext, b.h, b.n_sub, b.diags, self.parallel)
        b.post(1)
        self._elapsed += 1
        c = self.spec_task.program_steps
        for i in np.flatnonzero(b.ints[:, K.I_K] >= c):
            b.roll_program(i, self._rngs[i])
        rewards = b.out[:, K.O_REWARD].copy()
        terminated = b.out[:, K.O_FAULT] != 0.0
        truncated = ~terminated & (self._elapsed >= self.max_episode_steps) if self.max_episode_steps else \
            np.zeros(self.num_envs, dtype=bool)
        infos = self._infos()
        if self.autoreset_mode == AutoresetMode.NEXT_STEP:
            # rows that ended last step restart now; their step above was wasted but harmless
            # (their outputs are overwritten), which keeps this one batched kernel call
            redo = np.flatnonzero(self._needs_reset)
            for i in redo:
                self._reset_row(i)
                rewards[i] = 0.0
                terminated[i] = truncated[i] = False
            if len(redo):
                self._merge_rows(infos, redo)
            self._needs_reset = terminated | truncated
            obs = b.obs.copy()
        else:  # SAME_STEP
            done = np.flatnonzero(terminated | truncated)
            obs = b.obs.copy()
            if len(done):
                final_obs = np.zeros_like(obs)
                final_obs[done] = obs[done]
                fin = [step_info(b.out[i].tolist()) for i in done]
                final_info = {k: np.zeros(self.num_envs) for k in INFO_KEYS}
                for k, col in INFO_KEYS.items():
                    final_info[k][done] = b.out[done, col]
                    final_info["_" + k] = np.isin(np.arange(self.num_envs), done)
                for i in done:
                    self._reset_row(i)
                    obs[i] = b.obs[i]
                infos["final_obs"] = final_obs
                infos["_final_obs"] = np.isin(np.arange(self.num_envs), done)
                infos["final_info"] = final_info
                infos["_final_info"] = infos["_final_obs"]
                infos["final_info_list"] = fin  # per-row dicts in single-env form, for adapters
                self._merge_rows(infos, done)
        return obs, rewards, terminated, truncated, infos

    def _infos(self) -> dict:
        b, n = self._b, self.num_envs
        out = {k: b.out[:, col].copy() for k, col in INFO_KEYS.items()}
        out["currents_a"] = b.out[:, K.O_I1:K.O_I2 + 1].copy()
        out["reward_terms"] = {"tracking": b.out[:, K.O_TRACK].copy(), "action_rate": b.out[:, K.O_RATE].copy(),
                               "air": b.out[:, K.O_AIR].copy()}
        mask = np.ones(n, dtype=bool)
        for k in list(out):
            out["_" + k] = mask
        return out

    def _merge_rows(self, infos: dict, rows) -> None:
        """Overwrite the info entries of freshly reset rows and attach their reset draws."""
        b, n = self._b, self.num_envs
        for k, col in INFO_KEYS.items():
            infos[k][rows] = b.out[rows, col]
        infos["currents_a"][rows] = b.out[rows, K.O_I1:K.O_I2 + 1]
        for t, col in (("tracking", K.O_TRACK), ("action_rate", K.O_RATE), ("air", K.O_AIR)):
            infos["reward_terms"][t][rows] = b.out[rows, col]
        params = np.empty(n, dtype=object)
        for i in rows:
            params[i] = b.params[i].to_dict()
        infos["params"] = params
        infos["_params"] = np.isin(np.arange(n), rows)

    def reset_info(self, i: int) -> dict:
        """Single-env form of sub-env i's current reset info."""
        return reset_info(self._b, i, self._kinds[i])
