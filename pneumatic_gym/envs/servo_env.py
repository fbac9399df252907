"""``ServoPneumatic-v0`` / ``ServoPneumaticForce-v0``: the single-actuator Gymnasium env."""

from __future__ import annotations

import inspect
from dataclasses import MISSING, fields
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ..integrator import advance
from ..params import ActuatorParams
from . import kernels as K
from .batch import Batch, PlantView
from .episode import check_options, draw_episode
from .info import cost_info, episode_info, step_info
from .render import RENDER_FPS, RENDER_MODES, FrameCache, frame_rate, video_fps
from .rewards import TERM_NAMES
from .task import OBS_BOUND, TaskSpec, check_episode, dead_band_action, make_spec


class ServoPneumaticEnv(gym.Env):
    r"""
    ## Description
    A ø10 mm double-acting pneumatic cylinder (stroke ≈ 0.194 m) driven by two proportional
    3-way valves, one per chamber, simulated with the full model of Trentini, dos Santos &
    Ferreira (arXiv 2011.06659): LuGre friction, chamber thermodynamics with wall heat
    transfer, both seals leaking, valve spool dynamics, resistive pipes with transport delay,
    hard stops. The agent sets the two solenoid currents every ``control_dt_s`` (1 ms); the
    integrator takes ``n_substeps = control_dt_s / sim_dt_s`` steps in one numba call.

    * ``task="position"`` (``ServoPneumatic-v0``): track a reference rod position.
    * ``task="force"`` (``ServoPneumaticForce-v0``): the rod pushes against a compliant
      environment (a spring-damper at ``contact_position_m``, force only while x ≥ x_c) and
      tracks a reference contact force.

    References (``references.py``) are drawn per episode from ``np_random``: step,
    multistep, sine, chirp, trapezoidal and minimum-jerk (S-curve) point-to-point profiles,
    inside the usable stroke (stroke minus ``stroke_margin_m`` at each stop) or inside
    ``force_range_n``.

    ## Action Space
    ``Box(-1, 1, (2,), float32)``. Current of valve j: ``i_j = max_current_a * clip(a_j, -1, 1)``.
    Out-of-range actions are clipped (the clipped value is also what ``prev_action`` reports and
    the action-rate term sees). A NaN/inf action or a shape other than (2,) raises ``ValueError``
    and leaves the env untouched. With a control latency of d samples (randomized), the current
    applied during step k is that of action k - d (zero before the episode start).

    Dead band: the valve spools overlap their ports, so a steady |a_j| ≤ 0.086 (paper preset,
    0.5 A) opens nothing: the spool travel K_sol i / (2 k_s) stays inside the overlap p_w − R_h.
    ``env.unwrapped.dead_band_action`` gives the value for the env's nominal plant.

    | Num | Action                               | Control Min | Control Max | Type (Unit)       |
    |-----|--------------------------------------|-------------|-------------|-------------------|
    | 0   | solenoid current of valve 1 (cap side; + opens supply → chamber 1, − opens chamber 1 → exhaust) | -1 | 1 | current (A / max_current_a) |
    | 1   | solenoid current of valve 2 (rod side; + opens supply → chamber 2, − opens chamber 2 → exhaust) | -1 | 1 | current (A / max_current_a) |

    ## Observation Space
    Flat ``Box(-10, 10, (n,), float32)``; each field is its SI value divided by a fixed scale,
    so that the physical value is ``obs[env.unwrapped.obs_layout[key]] * env.unwrapped.obs_scale[key]``.
    Values are clipped to ±10 (reached only in extreme pressure spikes). x, v, p1, p2 and the
    force carry the episode's sensor noise; ``error`` is computed from the noisy measurement.
    Optional encoder quantization of x and a pressure-sensor lag (``RandomizationRanges``,
    off by default) act on the observation too (docs/environment.md#sensor-models).

    | Key          | Size | Observation                                              | Scale                | Type (Unit) |
    |--------------|------|----------------------------------------------------------|----------------------|-------------|
    | x            | 1    | rod position, 0 = mid-stroke, + extends                  | stroke / 2           | position (m) |
    | v            | 1    | rod velocity                                             | 2 m/s                | velocity (m/s) |
    | p1           | 1    | chamber 1 (cap side) absolute pressure                   | nominal supply p     | pressure (Pa) |
    | p2           | 1    | chamber 2 (rod side) absolute pressure                   | nominal supply p     | pressure (Pa) |
    | force        | 1    | measured contact force (force task only)                 | force_range_n[1]     | force (N) |
    | ref          | 1    | reference now                                            | stroke/2 or force_range_n[1] | position (m) or force (N) |
    | ref_preview  | P    | reference ``preview_steps`` control steps ahead          | as ref               | position (m) or force (N) |
    | error        | 1    | ref − measured x (or measured force)                     | as ref               | position (m) or force (N) |
    | prev_action  | 2    | last (clipped) commanded currents                        | max_current_a        | current (A) |
    | t1, t2       | 1+1  | chamber temperatures (``include_temperatures``)           | 300 K                | temperature (K) |
    | xs1, xs2     | 1+1  | spool positions (``include_spools``)                      | nominal spool travel | position (m) |
    | param:<name> | 1 each | randomized parameters, SI, and ``latency_s`` (``include_privileged``, for an asymmetric critic) | fixed per field | SI unit of the field |

    ## Rewards
    See ``rewards.py``: ``reward = tracking + action_rate + air`` with
    ``tracking = tracking_weight * ((1 - b) max(0, 1 - |ref - y| / e_max) + b exp(-|ref - y| / e_k))``
    ∈ [0, w] (y true position or force; e_max the usable stroke or the force range top; b =
    ``tracking_kernel_weight``, default 0, e_k = ``tracking_kernel_scale``), ``action_rate =
    -action_rate_weight * mean((a - a_prev)^2)``, ``air = -air_weight * (supply air this step)
    / (1e-4 kg/s * control_dt_s)``. The terms are in ``info["reward_terms"]`` and sum exactly to
    the reward. Tracking is never negative, so ending early never pays.

    ## Starting State
    Rod at rest, spools centred, both chambers at ambient pressure and temperature, pipes empty.
    Position task: x0 ~ U(usable stroke); force task: x0 = x_c − U(0, approach_gap_m), just
    short of the contact. With ``randomize=True`` the parameters, sensor noise and latency are
    drawn first (``randomization.py``); every ``info`` of the episode, reset and step, holds them (``"params"``, ``"sensor"``)
    and the reference kind.

    ## Episode End
    * Termination: only on a numerical fault of the integrator (``info["fault"] != 0``, a
      ``pneumatic_gym.layout.FAULT_*`` code). No penalty is attached.
    * Truncation: the registered time limit, 2000 steps (2 s at the default 1 ms).
    References longer than ``reference_duration_s`` continue with a new program (its preview
    does not see across the boundary).

    ## Cost
    Off by default. With ``cost_limits`` (``True``: :class:`~pneumatic_gym.safety.limits.Limits`
    derived from the nominal actuator; or a Limits, a dict of limits, a limits file) every
    ``info``, reset and step, also holds ``"cost"`` and its parts ``"cost_current"``,
    ``"cost_end_speed"``, ``"cost_pressure"`` (0/1 indicators from the true state after the step
    and the currents applied in it; ``cost`` is their sum), Safety-Gymnasium's convention
    (:mod:`pneumatic_gym.safety.cost`). Observations, rewards and the other info values are
    the same with and without it.

    ## Arguments
    ``gym.make("ServoPneumatic-v0", **kwargs)``; reset options: ``{"params": {field: value} or
    ActuatorParams}`` pins parameters for that episode (over the draw), ``{"reference": {"kind":
    str, "values": SI array per step}}``, ``{"x0_m": float}``; invalid options raise ``ValueError``
    and leave the env unchanged. The table is generated from :class:`~pneumatic_gym.envs.task.TaskSpec`,
    the one place that types and defaults the arguments (``arguments_table()``; a test ties them).

    | Parameter | Type | Default | Description |
    |---|---|---|---|
    | task | str | 'position' | "position" or "force" |
    | control_dt_s | float | 0.001 | control interval (s) |
    | sim_dt_s | float | 0.0001 | integration step (s); n_substeps = control_dt_s / sim_dt_s |
    | max_current_a | float | 0.5 | current at action +-1 (A) |
    | randomize | bool | True | domain randomization; False = nominal, noiseless, no latency |
    | ranges | RandomizationRanges | RandomizationRanges() | randomization ranges, or a profile name: "default", "rig", "rig2" |
    | reference | ReferenceConfig | ReferenceConfig() | reference generator ranges and kinds |
    | reference_duration_s | float | 2.0 | length of one reference program (s) |
    | preview_steps | tuple[int, ...] | (10, 20, 50) | reference preview offsets (control steps) |
    | stroke_margin_m | float | 0.01 | reference keeps this far from each stop (m) |
    | force_range_n | tuple[float, float] | (2.0, 30.0) | force reference range (N) |
    | contact_position_m | float | 0.0 | nominal contact position, force task (m) |
    | contact_stiffness_n_per_m | float | 20000.0 | nominal contact stiffness, force task (N/m) |
    | contact_damping_n_s_per_m | float | 20.0 | nominal contact damping, force task (N s/m) |
    | approach_gap_m | float | 0.005 | max start distance short of the contact (m) |
    | tracking_weight | float | 1.0 | reward weight of the tracking term |
    | action_rate_weight | float | 0.01 | reward weight of the action-rate term |
    | air_weight | float | 0.0 | reward weight of the air term |
    | tracking_kernel_weight | float | 0.0 | share b of the tracking weight on the sharp kernel, in [0, 1] |
    | tracking_kernel_scale | float | 0.002 | width e_k of the sharp tracking kernel (m or N) |
    | include_temperatures | bool | False | observe the chamber temperatures |
    | include_spools | bool | False | observe the spool positions |
    | include_privileged | bool | False | observe the randomized parameters (asymmetric critic) |
    | nominal_params | ActuatorParams \| None | None | nominal actuator, or a preset name ("paper", "rig", "rig2"); None = ActuatorParams.paper() |
    | cost_limits | Limits \| None | None | safety cost in info ("cost", "cost_<part>"): None = off; True = Limits of the nominal actuator; a Limits, a dict of limits or a limits file |
    | render_mode | str \| None | None | "rgb_array", "rgb_array_list" or "human" (single env) |

    Rendering: the env draws a frame every ``render_every_steps`` = round(1 / (50 control_dt_s))
    steps (20 at 1 ms), and ``metadata["render_fps"]`` is the number of frames a recorder gets
    per simulated second, so every video plays in real time. "rgb_array" (what ``RecordVideo``,
    SB3's ``VecVideoRecorder`` and rl_zoo3's ``record_video`` use: one ``render()`` per step):
    ``render_fps`` = 1 / control_dt_s, and ``render()`` returns the frame drawn at most
    ``render_every_steps - 1`` steps ago (read-only; the same array until the next redraw).
    "rgb_array_list": ``render()`` returns the frames drawn since the last call, ``render_fps`` =
    1 / (render_every_steps control_dt_s); "human" redraws at that rate.

    ## Version History
    * v0: initial release.
    """

    metadata = {"render_modes": list(RENDER_MODES), "render_fps": RENDER_FPS}
    reward_terms = TERM_NAMES
    frame_rate = staticmethod(frame_rate)

    def __init__(self, render_mode: str | None = None, **kwargs):
        """``kwargs``: the fields of :class:`TaskSpec` (the Arguments table); unknown names raise ``TypeError``."""
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode = {render_mode!r}: choose from {self.metadata['render_modes']}")
        self.spec_task: TaskSpec = make_spec(**kwargs)
        self.render_mode = render_mode
        self.control_dt_s = self.spec_task.control_dt_s
        self.sim_dt_s = self.spec_task.sim_dt_s
        self.n_substeps = self.spec_task.n_substeps
        self.nominal_params: ActuatorParams = self.spec_task.nominal
        self.cost_limits = self.spec_task.cost_limits
        self._alloc(self.spec_task.history_rows())
        self.obs_layout: dict[str, slice] = dict(self._b.layout)
        self.obs_scale: dict[str, float] = dict(self._b.scale)
        self.action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.observation_space = spaces.Box(-OBS_BOUND, OBS_BOUND, (self._b.nobs,), np.float32)
        self.render_every_steps, _ = self.frame_rate(self.control_dt_s)
        self.metadata = {**type(self).metadata, "render_fps": video_fps(render_mode, self.control_dt_s)}
        self._frames: list = []
        self._cache = FrameCache(self.render_every_steps)
        self._steps = 0
        self._kind: str | None = None
        self._episode_info: dict = {}
        self._renderer = None
        self._trace = None

    def _alloc(self, hist_rows: int) -> None:
        self._b = Batch(self.spec_task, 1, hist_rows)
        self._bind()

    def _bind(self) -> None:
        """Cache the kernel argument views (rebuilt after unpickling: pickle copies views)."""
        b = self._b
        self._row = (b.states[0], b.hists[0], b.prms[0])
        self._pre = (b.ring, b.counters, b.currents, b.config)
        self._cur, self._diag0 = b.currents[0], b.diags[0]
        self._nprog = self.spec_task.program_steps
        self._post = (
            b.states,
            b.diags,
            b.currents,
            b.refs,
            b.noise,
            b.sensor_models,
            b.pressure_lag,
            b.ring,
            b.counters,
            b.episode_values,
            b.offsets,
            b.obs_index,
            b.obs_inv_scale,
            b.config,
        )

    @property
    def params(self) -> ActuatorParams | None:
        """The parameters of the current episode."""
        return self._b.params[0]

    def plant_view(self) -> PlantView:
        """The true plant as the env holds it (read-only views, valid until the next ``reset``):
        what an optimal-control oracle plans from (``pneumatic_gym.control.oracle``). Planning
        with :func:`~pneumatic_gym.integrator.advance` on copies of these arrays predicts the
        env's next steps exactly."""
        b = self._b
        views = [a.view() for a in (b.states[0], b.diags[0], b.hists[0], b.prms[0], b.ring[0], b.refs[0])]
        for a in views:
            a.flags.writeable = False
        state, diag, hist, prm, ring, refs = views
        c = b.counters[0]
        return PlantView(
            state, diag, hist, prm, ring, refs,
            head=int(c[K.CNT_HEAD]), latency_steps=int(c[K.CNT_LATENCY]), ref_index=int(c[K.CNT_STEP]),
            max_current_a=float(b.config[K.CFG_IMAX]), sim_dt_s=b.h, n_substeps=b.n_sub,
            force_task=self.spec_task.task == "force",
        )  # fmt: skip

    @property
    def dead_band_action(self) -> float:
        """|action| below which the nominal valves stay shut: 2 k_s (p_w - R_h) / (K_sol max_current_a)."""
        return dead_band_action(self.nominal_params, self.spec_task.max_current_a)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        opts = check_options(self.spec_task, options)
        old_rng, old_seed = self._np_random, self._np_random_seed
        old_state = None if old_rng is None else old_rng.bit_generator.state
        super().reset(seed=seed)
        try:
            ep = draw_episode(self.spec_task, self.np_random, opts)
        except ValueError:
            self._np_random, self._np_random_seed = old_rng, old_seed
            if old_rng is not None:
                old_rng.bit_generator.state = old_state  # type: ignore[assignment]  # saved above when not None
            raise
        check_episode(self.spec_task, ep.params, "params" in opts)
        rows = self.spec_task.history_rows([ep.params])
        if rows > self._b.hists.shape[1]:
            self._alloc(rows)
        self._b.write(0, ep)
        self._kind = ep.kind
        self._steps = 0
        if self.render_mode is not None:
            self._trace_reset()
            self._frames = []
            self._cache.reset()
            self._frame()
        e = self._episode_info = episode_info(self._b, 0, ep.kind)
        info = {"params": dict(e["params"]), "sensor": dict(e["sensor"]), "reference_kind": ep.kind}
        v = self._b.outputs[0].tolist()
        info.update(step_info(v))  # = reset_info, drawn once
        if self.cost_limits is not None:
            info.update(cost_info(self.cost_limits, v))
        return self._b.obs[0].copy(), info

    def step(self, action):
        a = np.asarray(action, dtype=np.float64)
        if a.shape != (2,):
            raise ValueError(f"action must have shape (2,), got {a.shape}")
        b = self._b
        if K.pre_step(a.reshape(1, 2), *self._pre) >= 0:
            raise ValueError(f"action must be finite, got {action!r}")
        s, hh, p = self._row
        i1, i2 = self._cur
        advance(s, hh, p, i1, i2, 0.0, b.h, b.n_sub, self._diag0)
        K.post_step(*self._post, 1, b.obs, b.outputs)
        if b.counters[0, K.CNT_STEP] >= self._nprog:
            b.roll_program(0, self.np_random)
        v = b.outputs[0].tolist()
        if self._trace is not None:
            self._trace_push(v)
            self._steps += 1
            self._cache.tick()
            if self._steps % self.render_every_steps == 0:
                self._frame()
        info = step_info(v)
        if self.cost_limits is not None:
            info.update(cost_info(self.cost_limits, v))
        e = self._episode_info  # fresh dicts every step: callers keep infos
        info["params"], info["sensor"], info["reference_kind"] = (
            dict(e["params"]),
            dict(e["sensor"]),
            e["reference_kind"],
        )
        return b.obs[0].copy(), v[K.OUT_REWARD], v[K.OUT_FAULT] != 0.0, False, info

    # rendering ---------------------------------------------------------------
    def _trace_reset(self):
        from .render import Trace

        self._trace = Trace(self.control_dt_s)
        self._trace_push(self._b.outputs[0].tolist())

    def _trace_push(self, v):
        self._trace.push(v[K.OUT_X], v[K.OUT_REF], v[K.OUT_FORCE], v[K.OUT_P1], v[K.OUT_P2])

    def _frame(self):
        """Every ``render_every_steps`` steps: "human" redraws, "rgb_array_list" keeps a frame."""
        if self.render_mode == "human":
            self._draw()
        elif self.render_mode == "rgb_array_list":
            self._frames.append(self._draw())

    def _draw(self):
        from .render import Renderer

        if self._renderer is None:
            self._renderer = Renderer(self.spec_task, "human" if self.render_mode == "human" else "rgb_array")
        return self._renderer.draw(self._b.states[0], self._trace, self._b.params[0])

    def render(self):
        """ "rgb_array": the frame, redrawn every ``render_every_steps`` steps (a recorder's frame
        per step plays in real time at ``metadata["render_fps"]``); "rgb_array_list": the frames
        drawn (one every ``render_every_steps`` steps) since the last call."""
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array' or 'human'")
            return None
        if self._trace is None:
            return None
        if self.render_mode == "rgb_array_list":
            frames, self._frames = self._frames, []
            return frames
        if self.render_mode == "human":
            return self._draw()
        return self._cache.get(self._draw)

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __getstate__(self):
        d = self.__dict__.copy()
        d["_renderer"] = None  # matplotlib figures do not pickle; redrawn on demand
        for k in ("_row", "_pre", "_cur", "_diag0", "_post"):
            d.pop(k, None)
        return d

    def __setstate__(self, d):
        self.__dict__.update(d)
        self._bind()


def _init_signature() -> inspect.Signature:
    """``__init__``'s keywords are :class:`TaskSpec`'s fields; shown so help() and IDEs list them."""
    kw = inspect.Parameter.KEYWORD_ONLY
    params = [
        inspect.Parameter("self", inspect.Parameter.POSITIONAL_OR_KEYWORD),
        inspect.Parameter(
            "render_mode", inspect.Parameter.POSITIONAL_OR_KEYWORD, default=None, annotation="str | None"
        ),
    ]
    for f in fields(TaskSpec):
        factory: Any = f.default_factory
        default = f.default if factory is MISSING else factory()
        params.append(inspect.Parameter(f.name, kw, default=default, annotation=f.type))
    return inspect.Signature(params)


ServoPneumaticEnv.__init__.__signature__ = _init_signature()  # type: ignore[attr-defined]
