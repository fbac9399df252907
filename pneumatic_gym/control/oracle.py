"""An optimal-control oracle: receding-horizon MPPI that plans with the env's own simulator.

It knows everything a real controller cannot: the episode's true parameters, the full noise-free
state (pressures, temperatures, spools, bristle deflection, pipe history), the latency ring and
the whole reference. Every control step it rolls ``samples`` candidate action sequences of
``horizon_steps`` control steps out from copies of the env's arrays
(:meth:`ServoPneumaticEnv.plant_view`, :mod:`.oracle_kernel`: the same integrator, step and
substeps, so the prediction is exact) and applies the first action of the cost-weighted mean
(MPPI, Williams et al. 2017). Candidates: the previous plan shifted by one step, Gaussian
perturbations of it on ``knot_steps``-spaced knots (linearly interpolated: smooth actions), and
a few fixed sequences (hold, full extend, full retract, both valves exhausting), so a move
that the perturbations cannot find is still on the table.

It acts through :func:`pneumatic_gym.benchmark.rollout.rollout` like every agent (its
``predict`` ignores the observation and reads its env's plant), so its scores are achievable
closed-loop scores on the same scenarios, not a relaxation. The benchmark's stored frontier is
made by ``pneumatic-gym frontier`` (:mod:`pneumatic_gym.commands.frontier`; each stored file holds
its commands and cost, docs/results.md the story).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from . import cascade_kernel as CK
from . import oracle_kernel as OK


@dataclass(frozen=True)
class OracleSettings:
    """The planner's budget and cost (errors in the task's unit: m or N)."""

    horizon_steps: int = 60
    """control steps each candidate looks ahead"""
    knot_steps: int = 6
    """control steps between the perturbation knots (linear in between)"""
    samples: int = 48
    """candidate sequences per control step (the fixed ones included)"""
    noise_std: float = 0.35
    """std of the knot perturbations of half the samples (normalized action units)"""
    fine_noise_std: float = 0.05
    """std of the other half's: fine corrections near the reference"""
    bang_steps: tuple[int, ...] = ()
    """durations [control steps] of the bang candidates: full extend (a = +1, -1) or full retract
    for that long, then the base (cascade; without a base: zero), two per duration. They hold the
    time-optimal switching moves of large steps, which Gaussian perturbations of the cascade's
    braking rarely reach"""
    tail_steps: int = 0
    """control steps each candidate goes on with the cascade alone after its horizon (their cost
    counts: the base's cost-to-go; needs a cascade base)"""
    update: str = "mppi"
    """how the plan is updated: "mppi" (cost-weighted mean of the candidates) or "best" (the
    lowest-cost candidate, so the executed plan never costs more over its horizon than the
    shifted previous plan or the plain base)"""
    temperature: float = 0.05
    """MPPI lambda as a fraction of the candidates' mean cost above the best"""
    base: str = "cascade"
    """"cascade": candidates are residuals on the cascade run on the true state, with its
    tuned gains and the episode's true plant constants (warm start: the plain cascade is a
    candidate); "cascade_rig": the same with the gains tuned on the rig training plants (the
    strongest baseline of the rig suites, so the oracle starts from it there); "none":
    candidates are the actions themselves"""
    error_scale: float = 1e-3
    """tracking error that costs 1 per step (m or N); 1 mm for position"""
    w_rate: float = 0.02
    """cost of a squared action change per step, per channel"""
    w_air: float = 0.0
    """cost of the air drawn over the horizon, per air_scale_kg"""
    air_scale_kg: float = 1e-6
    gap_cost: bool = False
    """force task: out of contact, the error is taken against the contact spring's force at the
    gap, k_c (x - x_c) < 0, instead of zero, so a candidate that closes the gap costs less even
    when neither it nor its tail reaches the wall within the look-ahead (on a slow plant far from
    the wall every candidate otherwise costs the same and the plan drifts); in contact the
    error is the true one. Position task: no effect"""
    replan_steps: int = 1
    """control steps between plans: in between, the last plan's next action is applied (the
    residual on the shadow cascade, which still closes the loop on the true state every step),
    so the planning cost falls by this factor; 1: a plan every step"""
    parallel: bool = False
    """spread the candidates over the cores (prange); the serial kernel suits one process per core"""

    def __post_init__(self):
        for name in ("horizon_steps", "knot_steps", "samples", "replan_steps"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ValueError(f"OracleSettings.{name} = {v!r} must be an integer >= 1")
        if any(isinstance(k, bool) or not isinstance(k, int) or k < 1 for k in self.bang_steps):
            raise ValueError(f"OracleSettings.bang_steps = {self.bang_steps!r} must be integers >= 1")
        if self.samples < N_FIXED + 2 * len(self.bang_steps) + 2:
            raise ValueError(
                f"OracleSettings.samples = {self.samples} must be >= {N_FIXED + 2 * len(self.bang_steps) + 2} "
                f"(the fixed and bang candidates and two perturbations)"
            )
        if isinstance(self.tail_steps, bool) or not isinstance(self.tail_steps, int) or self.tail_steps < 0:
            raise ValueError(f"OracleSettings.tail_steps = {self.tail_steps!r} must be an integer >= 0")
        if self.tail_steps and self.base not in CASCADE_BASES:
            raise ValueError(
                f"OracleSettings.tail_steps needs a cascade base {CASCADE_BASES} (the tail runs the base alone)"
            )
        if self.update not in ("mppi", "best"):
            raise ValueError(f"OracleSettings.update = {self.update!r}: choose 'mppi' or 'best'")
        if self.base not in (*CASCADE_BASES, "none"):
            raise ValueError(f"OracleSettings.base = {self.base!r}: choose one of {[*CASCADE_BASES, 'none']}")
        for name in ("noise_std", "fine_noise_std", "temperature", "error_scale", "air_scale_kg"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"OracleSettings.{name} = {v!r} must be finite and > 0")
        for name in ("w_rate", "w_air"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v >= 0):
                raise ValueError(f"OracleSettings.{name} = {v!r} must be finite and >= 0")

    def to_dict(self) -> dict:
        return asdict(self)


CASCADE_BASES = ("cascade", "cascade_rig")
"""The baselines (:data:`~pneumatic_gym.control.baselines.BASELINES`) the oracle can plan residuals on."""

N_FIXED = 2
"""Deterministic candidates: the previous plan shifted by one step, and zero (with the
cascade base: the plain cascade; without: both valves held at zero current)."""


class OraclePlanner:
    """MPPI over one env's plant; :meth:`act` returns the next action (normalized, clipped)."""

    def __init__(self, settings: OracleSettings, seed: int, base: tuple | None = None):
        """``base``: (gains vector, preview offsets) of the cascade when ``settings.base`` is a
        cascade; its plant constants are set per episode (:meth:`reset`)."""
        self.s = settings
        self.rng = np.random.default_rng(seed)
        h = settings.horizon_steps
        self.mean = np.zeros((h, 2))
        n_knots = -(-h // settings.knot_steps) + 1
        t = np.arange(h) / settings.knot_steps
        j = np.minimum(t.astype(np.int64), n_knots - 2)
        self._interp = (j, t - j, n_knots)
        self.seqs = np.zeros((settings.samples, h, 2))
        self.costs = np.zeros(settings.samples)
        self.w = np.array(
            [
                settings.error_scale,
                settings.w_rate,
                settings.w_air,
                settings.air_scale_kg,
                float(settings.tail_steps),
                float(settings.gap_cost),
            ]
        )
        self.use_base = settings.base in CASCADE_BASES
        if self.use_base and base is None:
            raise ValueError(f"OracleSettings.base = {settings.base!r} needs the cascade's gains and preview offsets")
        g, offsets = base if base is not None else (np.zeros(CK.NG), np.zeros(0, dtype=np.int64))
        self.g, self.offsets = np.asarray(g, dtype=float), np.asarray(offsets, dtype=np.int64)
        self.c = np.zeros(CK.NC)
        self.st = np.zeros((1, CK.NS))
        self._meas = np.zeros((1, CK.M_PREVIEW + len(self.offsets)))
        self._act = np.zeros((1, 2))
        self.plans = 0
        self._step = 0  # control steps since the episode's start (replan_steps)

    def reset(self, constants: np.ndarray | None = None) -> None:
        """A new episode: the plan and the cascade state restart; ``constants``: the cascade's
        plant constants of the episode's true plant."""
        self.mean[:] = 0.0
        self.st[:] = 0.0
        self._step = 0
        if constants is not None:
            self.c = np.asarray(constants, dtype=float)

    def _candidates(self) -> None:
        s, seqs = self.s, self.seqs
        j, f, n_knots = self._interp
        seqs[0] = self.mean
        seqs[1] = 0.0
        amp = 2.0 if self.use_base else 1.0  # a residual of 2 saturates whatever the base
        for c, k in enumerate(s.bang_steps):
            for d, sign in enumerate((1.0, -1.0)):
                row = seqs[N_FIXED + 2 * c + d]
                row[:] = 0.0
                row[:k, 0], row[:k, 1] = sign * amp, -sign * amp
        n0 = N_FIXED + 2 * len(s.bang_steps)
        n = s.samples - n0
        std = np.where(np.arange(n) < n // 2, s.noise_std, s.fine_noise_std)[:, None, None]
        knots = self.rng.normal(0.0, 1.0, (n, n_knots, 2)) * std
        noise = knots[:, j] * (1.0 - f)[None, :, None] + knots[:, j + 1] * f[None, :, None]
        seqs[n0:] = self.mean[None] + noise
        if not self.use_base:
            np.clip(seqs, -1.0, 1.0, out=seqs)

    def _plan(self, view) -> np.ndarray:
        """The new plan: the lowest-cost candidate or the MPPI mean of them."""
        self._candidates()
        fn = OK.plan_costs_parallel if self.s.parallel else OK.plan_costs_serial
        plant = (view.state, view.hist, view.prm, view.ring)
        cfg = (view.head, view.latency_steps, view.max_current_a, view.sim_dt_s, view.n_substeps, view.force_task)
        base = (self.use_base, self.st, self.g, self.c, self.offsets)
        fn(self.seqs, plant, view.diag, view.refs, view.ref_index, cfg, self.w, base, self.costs)
        c = self.costs
        if self.s.update == "best":
            return self.seqs[int(np.argmin(c))].copy()
        best = float(c.min())
        spread = float(np.mean(c) - best)
        lam = self.s.temperature * spread if spread > 0 else 1.0
        wts = np.exp(-(c - best) / lam)
        wts /= wts.sum()
        return np.tensordot(wts, self.seqs, axes=1)

    def act(self, view) -> np.ndarray:
        """Plan from ``view`` (:class:`~pneumatic_gym.envs.batch.PlantView`); the action to apply."""
        if self._step % self.s.replan_steps == 0:
            plan = self._plan(view)
            self.plans += 1
        else:  # between plans: the last plan goes on (its shifted copy)
            plan = self.mean.copy()
        self._step += 1
        self.mean[:-1] = plan[1:]
        self.mean[-1] = plan[-1]
        b = np.zeros(2)
        if self.use_base:  # the shadow cascade takes its step on the true measurement
            OK.measure(self._meas[0], view.state, view.diag, view.refs, view.ref_index, self.offsets)
            CK.cascade_step(self._meas, np.zeros(1, dtype=np.int64), self.st, self.g, self.c, self.offsets, self._act)
            b = self._act[0]
        return np.clip(b + plan[0], -1.0, 1.0)


class OracleAgent:
    """SB3-style agent over the envs of a :func:`~pneumatic_gym.benchmark.rollout.rollout`:
    ``predict`` returns, for each env, its planner's action (the observation is not used:
    the oracle reads the true plant). ``seeds``: one sampling seed per env (the result of an
    episode does not depend on which other episodes run beside it). ``env_id``: whose tuned
    cascade gains the warm start uses (default: the first env's registered id)."""

    def __init__(self, envs, settings: OracleSettings | None = None, seeds=None, env_id: str | None = None):
        self.settings = settings or OracleSettings()
        self.envs = [e.unwrapped for e in envs]
        seeds = range(len(self.envs)) if seeds is None else seeds
        self._use_base = self.settings.base in CASCADE_BASES
        base = None
        if self._use_base:
            from .baselines import BASELINES
            from .pid import registered_env_id

            gains = BASELINES[self.settings.base].gains(env_id or registered_env_id(envs[0]))
            base = (gains.vector(), self.envs[0].spec_task.preview_steps)
        self.planners = [OraclePlanner(self.settings, int(s), base) for s in seeds]
        if len(self.planners) != len(self.envs):
            raise ValueError(f"{len(self.planners)} seeds for {len(self.envs)} envs")
        self._fresh = np.ones(len(self.envs), dtype=bool)

    def _constants(self, env) -> np.ndarray:
        from .cascade import plant_constants

        task = env.spec_task
        return plant_constants(env.params, float(env.control_dt_s), float(task.max_current_a), task.task == "force")

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        n = len(self.envs)
        fresh = self._fresh.copy()
        if episode_start is not None:
            fresh |= np.asarray(episode_start, dtype=bool).reshape(n)
        for p, e, f in zip(self.planners, self.envs, fresh):
            if f:
                p.reset(self._constants(e) if self._use_base else None)
        self._fresh[:] = False
        act = np.stack([p.act(e.plant_view()) for p, e in zip(self.planners, self.envs)]).astype(np.float32)
        return act, None
