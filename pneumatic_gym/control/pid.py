"""PID baseline for the position and force tasks, with SB3's ``predict`` interface.

One control signal u in [-1, 1] drives both valves antagonistically (a1 = +u feeds chamber 1
and vents chamber 2 through a2 = -u), so u > 0 pushes the rod out (+x, more contact force).

Per control step of h [s], for every env of a batch (Astrom & Hagglund, "Advanced PID control"):

* error e = r - y; proportional term kp e;
* derivative on the *measurement* (no kick at reference steps), low-pass filtered with time
  constant T_f: D_k = a D_{k-1} - kd (1 - a)(y_k - y_{k-1}) / h, a = T_f / (T_f + h);
* integral with conditional-integration anti-windup: I_k+1 = I_k + h ki e only while the
  output is unsaturated or the error drives it back out of saturation, and |I| <= u_max
  (back-calculation was dropped: with a small ki it parks the excess P action in I and
  leaves an offset after every saturated step);
* output saturation u_sat = clip(u, -u_max, u_max);
* dead-band compensation: the valve ports stay shut while |x_s| <= p_w - R_h (spool overlap);
  the steady spool position x_s = K_sol i / (2 k_s) gives the dead-band current
  i_db = 2 k_s (p_w - R_h) / K_sol. Outside a small ramp |u| < eps the command is mapped onto
  sign(u) (d + (1 - d)|u|), d = i_db / i_max, so the PID output acts on open ports only.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import numpy as np


@dataclass(frozen=True)
class PIDGains:
    """Gains of one task; 'unit' is m (position task) or N (force task)."""

    kp: float
    """proportional gain [1/unit] (normalized action per unit of error)"""
    ki: float
    """integral gain [1/(unit s)]"""
    kd: float
    """derivative gain [s/unit]"""
    derivative_filter_s: float = 2e-3
    """time constant T_f of the first-order derivative filter [s]"""
    u_max: float = 1.0
    """output saturation |u| <= u_max, in normalized action units (0, 1]"""
    deadband_ramp: float = 0.005
    """|u| below which the dead-band compensation ramps linearly to 0 (avoids chatter at e = 0)"""

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v) or v < 0:
                raise ValueError(f"PIDGains.{f.name} = {v!r}: must be a finite number >= 0")
        if not 0 < self.u_max <= 1:
            raise ValueError(f"PIDGains.u_max = {self.u_max!r}: valid (0, 1]")

    def to_dict(self) -> dict[str, float]:
        return asdict(self)


# log10 search box of the tuned fields per task (pneumatic_gym/control/tune.py); unit = m or N.
# T_f >= 1 ms = one control step: a faster filter is no filter at all and the search then
# finds knife-edge gains that fit the tuning references and limit-cycle elsewhere
SEARCH = {
    "position": {"kp": (0.0, 3.0), "ki": (-1.0, 3.0), "kd": (-3.0, 1.0), "derivative_filter_s": (-3.0, -1.5)},
    "force": {"kp": (-3.0, 0.5), "ki": (-3.0, 1.5), "kd": (-5.0, -1.0), "derivative_filter_s": (-3.0, -1.5)},
}


def deadband_current_a(params) -> float:
    """Current [A] at which the steady spool reaches the port edge: 2 k_s (p_w - R_h) / K_sol."""
    overlap = params.spool_half_width_m - params.port_radius_m
    return 2.0 * params.spool_spring_n_per_m * overlap / params.solenoid_gain_n_per_a


class PID:
    """Batched discrete PID (one independent controller per env), SI units."""

    def __init__(self, gains: PIDGains, dt_s: float, deadband: float = 0.0, n_envs: int = 1):
        if not 0 <= deadband < 1:
            raise ValueError(f"deadband = {deadband!r}: valid [0, 1) normalized action")
        self.gains, self.dt_s, self.deadband = gains, float(dt_s), float(deadband)
        self._alloc(n_envs)

    def _alloc(self, n: int):
        self.n_envs = n
        self.integral = np.zeros(n)
        self.deriv = np.zeros(n)
        self.y_prev = np.zeros(n)
        self.fresh = np.ones(n, dtype=bool)  # no previous measurement yet

    def reset(self, mask: np.ndarray | None = None):
        """Clear integrator and derivative filter of the envs where ``mask`` (all if None)."""
        m = slice(None) if mask is None else np.asarray(mask, dtype=bool)
        self.integral[m] = 0.0
        self.deriv[m] = 0.0
        self.fresh[m] = True

    def step(self, ref: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Control signal u[n] in [-1, 1] (before the antagonistic split) for ref, y [unit]."""
        g, h = self.gains, self.dt_s
        ref = np.asarray(ref, dtype=float).reshape(self.n_envs)
        y = np.asarray(y, dtype=float).reshape(self.n_envs)
        e = ref - y
        a = g.derivative_filter_s / (g.derivative_filter_s + h)
        dy = np.where(self.fresh, 0.0, y - self.y_prev)
        self.deriv = a * self.deriv - g.kd * (1 - a) * dy / h
        u = g.kp * e + self.integral + self.deriv
        u_sat = np.clip(u, -g.u_max, g.u_max)
        # integrate unless saturated in the direction the error pushes
        frozen = (u != u_sat) & (np.sign(e) == np.sign(u))
        self.integral = np.clip(np.where(frozen, self.integral, self.integral + h * g.ki * e), -g.u_max, g.u_max)
        self.y_prev = y
        self.fresh[:] = False
        return self.compensate(u_sat)

    def compensate(self, u: np.ndarray) -> np.ndarray:
        """Dead-band compensation, continuous: linear ramp for |u| < eps, then d + (1 - d)|u|."""
        d, eps = self.deadband, max(self.gains.deadband_ramp, 1e-12)
        mag = np.abs(u)
        out = np.where(mag < eps, mag * (d + (1 - d) * eps) / eps, d + (1 - d) * mag)
        return np.clip(np.sign(u) * out, -1.0, 1.0)


def policy_from_env(env, gains: PIDGains) -> PIDPolicy:
    """The registry's constructor (pneumatic_gym/control/baselines.py)."""
    return PIDPolicy.from_env(env, gains)


def antagonistic(u: np.ndarray) -> np.ndarray:
    """Actions [n, 2] = (+u, -u): valve 1 feeds chamber 1 while valve 2 vents chamber 2."""
    u = np.asarray(u, dtype=np.float32)
    return np.stack([u, -u], axis=-1)


def load_gains(env_id: str, gains_dir: Path | str | None = None) -> PIDGains:
    """The tuned gains of ``env_id`` from ``gains/pid.json`` (or ``gains_dir``), through the
    baselines' registry (one reader of the gains files, with its errors naming file and id)."""
    from .baselines import get

    return get("pid").gains(env_id, gains_dir)


class PIDPolicy:
    """A PID that reads the env's normalized observation and answers like an SB3 model.

    ``predict(obs, state, episode_start, deterministic)`` -> (actions, None) for obs of
    shape [obs_dim] or [n, obs_dim]; the controllers of the envs flagged in
    ``episode_start`` (or all of them when the batch size changes) are reset first.
    """

    def __init__(
        self, gains: PIDGains, obs_layout: dict, obs_scale: dict, measured_key: str, dt_s: float, deadband: float
    ):
        for key in (measured_key, "ref"):
            if key not in obs_layout or key not in obs_scale:
                raise KeyError(f"observation has no {key!r} entry; keys: {sorted(obs_layout)}")
        self.obs_layout, self.obs_scale, self.measured_key = obs_layout, obs_scale, measured_key
        self.pid = PID(gains, dt_s, deadband=deadband)

    @classmethod
    def from_env(cls, env, gains: PIDGains | None = None, *, use_deadband: bool = True) -> PIDPolicy:
        """Build from a (vector) env: layout, scales, control step and nominal plant of its task;
        gains default to the tuned ones of the env's id."""
        u = unwrapped_env(env)
        if gains is None:
            gains = load_gains(registered_env_id(env))
        task = u.spec_task
        task_key = "force" if task.task == "force" else "x"
        i_max = float(task.max_current_a)
        db = deadband_current_a(u.nominal_params) / i_max if use_deadband else 0.0
        return cls(gains, dict(u.obs_layout), dict(u.obs_scale), task_key, float(u.control_dt_s), db)

    def _read(self, obs: np.ndarray, key: str) -> np.ndarray:
        sl = self.obs_layout[key]
        return obs[:, sl].reshape(len(obs), -1)[:, 0].astype(float) * self.obs_scale[key]

    def reset(self, mask=None):
        self.pid.reset(mask)

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        obs = np.asarray(observation)
        single = obs.ndim == 1
        obs2 = obs[None] if single else obs
        n = len(obs2)
        if n != self.pid.n_envs:
            self.pid._alloc(n)
        elif episode_start is not None:
            self.pid.reset(np.asarray(episode_start, dtype=bool).reshape(n))
        u = self.pid.step(self._read(obs2, "ref"), self._read(obs2, self.measured_key))
        act = antagonistic(u)
        return (act[0] if single else act), None


def unwrapped_env(env):
    """The env object that carries obs_layout etc.: gym Env, gymnasium VectorEnv or SB3 adapter."""
    cur = env
    for _ in range(10):
        if hasattr(cur, "obs_layout"):
            return cur
        nxt = getattr(cur, "unwrapped", None)
        if nxt is not None and nxt is not cur and hasattr(nxt, "obs_layout"):
            return nxt
        cur = getattr(cur, "venv", None) or getattr(cur, "env", None)
        if cur is None:
            break
    raise TypeError(f"{type(env).__name__} exposes no obs_layout; pass a pneumatic_gym env")


def registered_env_id(env) -> str:
    """The Gymnasium id ``env`` was made from (its spec, or its unwrapped env's)."""
    spec = getattr(env, "spec", None) or getattr(unwrapped_env(env), "spec", None)
    if spec is None or not getattr(spec, "id", None):
        raise TypeError("cannot tell the env id (no spec); pass gains explicitly")
    return spec.id
