"""What the single and the batched env share: the task configuration, the observation
layout, the per-episode draw (pure: rng -> episode) and the N-row array state.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import MISSING, dataclass, field, fields
from functools import cached_property
from typing import Any

import numpy as np

from .. import layout as L
from ..integrator import DEFAULT_DT_S, advance
from ..params import ActuatorParams
from ..physics.friction import warn_if_not_passive
from ..state import history_length, initial_state, rest_history
from . import kernels as K
from .randomization import (
    RANDOMIZED_FIELDS,
    RandomizationRanges,
    SensorModel,
    least_passive_corner,
    max_tube_length_m,
    privileged_scales,
    randomize_params,
    ranges_from_dict,
    sample_sensor,
)
from .references import KINDS, ReferenceConfig, sample_reference
from .rewards import AIR_REFERENCE_FLOW_KG_PER_S, RewardWeights

TASKS = ("position", "force")
VELOCITY_SCALE_M_PER_S = 2.0
TEMPERATURE_SCALE_K = 300.0
OBS_BOUND = 10.0
OPTION_KEYS = ("params", "reference", "x0_m")


def _positive(name, v, unit):
    if (
        isinstance(v, bool)
        or not isinstance(v, (int, float, np.floating, np.integer))
        or not math.isfinite(v)
        or v <= 0
    ):
        raise ValueError(f"{name} = {v!r} must be a finite number > 0 [{unit}]")
    return float(v)


def _arg(default, doc: str, *, factory=None):
    """A TaskSpec field: the default and the one-line description of the env argument."""
    if factory is not None:
        return field(default_factory=factory, metadata={"doc": doc})
    return field(default=default, metadata={"doc": doc})


MAX_CURRENT_A = 0.5
"""Default valve current at action +-1 [A] (the identification's log check uses it too)."""


@dataclass(frozen=True)
class TaskSpec:
    """Everything an episode depends on except the rng: the env's keyword arguments.

    The one place that types, defaults and documents the arguments of ``gym.make(id, **kwargs)``
    and ``gym.make_vec``; the env docstring's Arguments table is :func:`arguments_table` of it
    (a test ties them). ``ranges``, ``reference`` and ``nominal_params`` also come as the plain
    dicts that ``EnvSpec.to_json`` writes, so ``gym.make(EnvSpec.from_json(env.spec.to_json()))``
    rebuilds the same env.
    """

    task: str = _arg("position", '"position" or "force"')
    control_dt_s: float = _arg(1e-3, "control interval (s)")
    sim_dt_s: float = _arg(DEFAULT_DT_S, "integration step (s); n_substeps = control_dt_s / sim_dt_s")
    max_current_a: float = _arg(MAX_CURRENT_A, "current at action +-1 (A)")
    randomize: bool = _arg(True, "domain randomization; False = nominal, noiseless, no latency")
    ranges: RandomizationRanges = _arg(None, "randomization ranges", factory=RandomizationRanges)
    reference: ReferenceConfig = _arg(None, "reference generator ranges and kinds", factory=ReferenceConfig)
    reference_duration_s: float = _arg(2.0, "length of one reference program (s)")
    preview_steps: tuple[int, ...] = _arg((10, 20, 50), "reference preview offsets (control steps)")
    stroke_margin_m: float = _arg(0.01, "reference keeps this far from each stop (m)")
    force_range_n: tuple[float, float] = _arg((2.0, 30.0), "force reference range (N)")
    contact_position_m: float = _arg(0.0, "nominal contact position, force task (m)")
    contact_stiffness_n_per_m: float = _arg(2.0e4, "nominal contact stiffness, force task (N/m)")
    contact_damping_n_s_per_m: float = _arg(20.0, "nominal contact damping, force task (N s/m)")
    approach_gap_m: float = _arg(0.005, "max start distance short of the contact (m)")
    tracking_weight: float = _arg(1.0, "reward weight of the tracking term")
    action_rate_weight: float = _arg(0.01, "reward weight of the action-rate term")
    air_weight: float = _arg(0.0, "reward weight of the air term")
    tracking_kernel_weight: float = _arg(0.0, "share b of the tracking weight on the sharp kernel, in [0, 1]")
    tracking_kernel_scale: float = _arg(0.002, "width e_k of the sharp tracking kernel (m or N)")
    include_temperatures: bool = _arg(False, "observe the chamber temperatures")
    include_spools: bool = _arg(False, "observe the spool positions")
    include_privileged: bool = _arg(False, "observe the randomized parameters (asymmetric critic)")
    nominal_params: ActuatorParams | None = _arg(None, "nominal actuator; None = ActuatorParams.paper()")

    def __post_init__(self):
        if self.ranges is None:
            object.__setattr__(self, "ranges", RandomizationRanges())
        elif isinstance(self.ranges, Mapping):  # the JSON form (train.py --randomization, config.yaml)
            object.__setattr__(self, "ranges", ranges_from_dict(dict(self.ranges)))
        if isinstance(self.reference, Mapping) or self.reference is None:
            object.__setattr__(self, "reference", _from_json(ReferenceConfig, self.reference))
        if isinstance(self.nominal_params, Mapping):
            object.__setattr__(self, "nominal_params", ActuatorParams.from_dict(self.nominal_params))
        object.__setattr__(self, "randomize", bool(self.randomize))
        object.__setattr__(self, "preview_steps", tuple(self.preview_steps))
        object.__setattr__(self, "force_range_n", tuple(self.force_range_n))
        _ = self.weights  # building RewardWeights validates them
        if self.task not in TASKS:
            raise ValueError(f"task = {self.task!r}: choose from {TASKS}")
        _positive("control_dt_s", self.control_dt_s, "s")
        _positive("sim_dt_s", self.sim_dt_s, "s")
        n_sub = round(self.control_dt_s / self.sim_dt_s)
        if n_sub < 1 or abs(n_sub * self.sim_dt_s - self.control_dt_s) > 1e-9 * self.control_dt_s:
            raise ValueError(
                f"control_dt_s = {self.control_dt_s:g} must be a whole multiple of sim_dt_s = {self.sim_dt_s:g}"
            )
        _positive("max_current_a", self.max_current_a, "A")
        _positive("reference_duration_s", self.reference_duration_s, "s")
        if any(int(p) != p or p < 1 for p in self.preview_steps):
            raise ValueError(f"preview_steps = {self.preview_steps!r}: need integers >= 1")
        lo, hi = self.force_range_n
        if not (0.0 <= lo < hi and math.isfinite(hi)):
            raise ValueError(f"force_range_n = {self.force_range_n!r}: need 0 <= lo < hi [N]")
        nom = ActuatorParams.paper() if self.nominal_params is None else self.nominal_params
        if not isinstance(nom, ActuatorParams):
            raise TypeError(f"nominal_params must be ActuatorParams, got {type(nom).__name__}")
        if self.task == "force":
            nom = nom.replace(
                contact_position_m=self.contact_position_m,
                contact_stiffness_n_per_m=self.contact_stiffness_n_per_m,
                contact_damping_n_s_per_m=self.contact_damping_n_s_per_m,
            )
        object.__setattr__(self, "nominal_params", nom)
        self._check_passivity()
        half = 0.5 * nom.stroke_m
        if not (0.0 <= self.stroke_margin_m < half):
            raise ValueError(f"stroke_margin_m = {self.stroke_margin_m!r} must be in [0, {half:g}) m")
        if self.task == "force":
            reach = abs(self.contact_position_m) + self.ranges.contact_position_m[1] + self.approach_gap_m
            if reach >= half - self.stroke_margin_m:
                raise ValueError(
                    "contact_position_m +- its randomization and approach_gap_m must stay inside the usable stroke"
                )

    def _check_passivity(self) -> None:
        """Warn (once per friction set) if the nominal set, or else the box around it, is not passive."""
        if warn_if_not_passive(self.nominal, "nominal_params: ", stacklevel=4) and self.randomize:
            warn_if_not_passive(least_passive_corner(self.nominal, self.ranges), "randomization box corner: ", 4)

    # derived -----------------------------------------------------------------
    @property
    def nominal(self) -> ActuatorParams:
        """The nominal actuator: ``nominal_params`` as resolved on construction (never None)."""
        assert isinstance(self.nominal_params, ActuatorParams)  # set by __post_init__
        return self.nominal_params

    @property
    def weights(self) -> RewardWeights:
        """The reward weights as one validated record."""
        return RewardWeights(
            self.tracking_weight,
            self.action_rate_weight,
            self.air_weight,
            self.tracking_kernel_weight,
            self.tracking_kernel_scale,
        )

    @property
    def n_substeps(self) -> int:
        return int(round(self.control_dt_s / self.sim_dt_s))

    @property
    def program_steps(self) -> int:
        """Control steps per reference program (a new one is drawn after them)."""
        return max(1, int(round(self.reference_duration_s / self.control_dt_s)))

    @property
    def ref_range(self) -> tuple[float, float]:
        """[lo, hi] of the reference: usable stroke [m] or force range [N]."""
        if self.task == "force":
            return float(self.force_range_n[0]), float(self.force_range_n[1])
        half = 0.5 * self.nominal.stroke_m - self.stroke_margin_m
        return -half, half

    @property
    def ref_scale(self) -> float:
        return self.force_range_n[1] if self.task == "force" else 0.5 * self.nominal.stroke_m

    @property
    def error_max(self) -> float:
        lo, hi = self.ref_range
        return hi if self.task == "force" else hi - lo

    @property
    def max_latency(self) -> int:
        return int(self.ranges.latency_steps[1]) if self.randomize else 0

    @cached_property
    def _draw_history(self) -> tuple[float, int]:
        """(longest tube any draw can have [m], the pipe-history rows it needs), once per spec."""
        nom = self.nominal
        longest = max_tube_length_m(nom, self.ranges) if self.randomize else nom.tube_length_m
        return longest, history_length(nom.replace(tube_length_m=longest).pipe_delay_s, self.sim_dt_s)

    def history_rows(self, params: Sequence[ActuatorParams] = ()) -> int:
        """Pipe-history length that holds any draw (and the given params). Called per reset:
        only a pinned tube longer than any draw costs a new computation."""
        longest, rows = self._draw_history
        pinned = max((p.tube_length_m for p in params), default=0.0)
        if pinned <= longest:
            return rows
        return history_length(self.nominal.replace(tube_length_m=pinned).pipe_delay_s, self.sim_dt_s)

    def obs_fields(self) -> list[tuple[str, list[int], float]]:
        """(key, raw indices of kernels.R_*, SI scale) in observation order."""
        nom, rs = self.nominal, self.ref_scale
        npv = len(self.preview_steps)
        f = [
            ("x", [K.MEAS_X], 0.5 * nom.stroke_m),
            ("v", [K.MEAS_V], VELOCITY_SCALE_M_PER_S),
            ("p1", [K.MEAS_P1], nom.supply_pressure_pa),
            ("p2", [K.MEAS_P2], nom.supply_pressure_pa),
        ]
        if self.task == "force":
            f.append(("force", [K.MEAS_FORCE], rs))
        f += [
            ("ref", [K.MEAS_REF], rs),
            ("ref_preview", list(range(K.MEAS_PREVIEW, K.MEAS_PREVIEW + npv)), rs),
            ("error", [K.MEAS_ERR], rs),
            ("prev_action", [K.MEAS_A1, K.MEAS_A2], self.max_current_a),
        ]
        if self.include_temperatures:
            f += [("t1", [K.MEAS_T1], TEMPERATURE_SCALE_K), ("t2", [K.MEAS_T2], TEMPERATURE_SCALE_K)]
        if self.include_spools:
            f += [("xs1", [K.MEAS_XS1], nom.spool_travel_m), ("xs2", [K.MEAS_XS2], nom.spool_travel_m)]
        if self.include_privileged:
            sc = privileged_scales(nom, self.ranges)
            for j, name in enumerate(self.privileged_names()):
                f.append((f"param:{name}", [K.MEAS_PREVIEW + npv + j], sc.get(name, 1.0)))
        return f

    def privileged_names(self) -> tuple[str, ...]:
        names = tuple(n for n in RANDOMIZED_FIELDS if self.task == "force" or not n.startswith("contact"))
        return names + ("latency_s",)

    def config_array(self) -> np.ndarray:
        """float64[N_CFG] of :data:`kernels.CONFIG_FIELDS`: what post_step needs of the task."""
        w = self.weights
        values = {
            "max_current_a": self.max_current_a,
            "tracking_weight": w.tracking,
            "action_rate_weight": w.action_rate,
            "air_weight": w.air,
            "error_max": self.error_max,
            "air_reference_kg": AIR_REFERENCE_FLOW_KG_PER_S * self.control_dt_s,
            "force_task": 1.0 if self.task == "force" else 0.0,
            "obs_bound": OBS_BOUND,
            "kernel_weight": w.kernel,
            "kernel_scale": w.kernel_scale,
        }
        return np.array([values[name] for name in K.CONFIG_FIELDS], dtype=np.float64)


def make_spec(**kwargs) -> TaskSpec:
    """The env kwargs -> :class:`TaskSpec` (unknown names raise ``TypeError``)."""
    return TaskSpec(**kwargs)


def _from_json(cls, value):
    """A config dataclass from its JSON dict form (lists back to tuples); None -> the defaults;
    ValueError naming an unknown field."""
    if value is None:
        return cls()
    if not isinstance(value, Mapping):
        return value
    valid = [f.name for f in fields(cls)]
    bad = sorted(set(value) - set(valid))
    if bad:
        raise ValueError(f"{cls.__name__}: unknown field(s) {bad}; valid: {valid}")
    return cls(**{k: tuple(v) if isinstance(v, list) else v for k, v in value.items()})


def arguments_table() -> str:
    """The Markdown Arguments table of the env docstring, generated from :class:`TaskSpec`."""
    rows = ["| Parameter | Type | Default | Description |", "|---|---|---|---|"]
    for f in fields(TaskSpec):
        factory: Any = f.default_factory
        default = repr(f.default) if factory is MISSING else f"{factory.__name__}()"
        kind = str(f.type).replace("|", "\\|")  # a Markdown cell may not hold a bare |
        rows.append(f"| {f.name} | {kind} | {default} | {f.metadata['doc']} |")
    rows.append('| render_mode | str \\| None | None | "rgb_array", "rgb_array_list" or "human" (single env) |')
    return "\n".join(rows)


def dead_band_action(params: ActuatorParams, max_current_a: float) -> float:
    """|action| below which a steady current keeps the spool inside its port overlap (valve shut)."""
    overlap = params.spool_half_width_m - params.port_radius_m
    return 2.0 * params.spool_spring_n_per_m * overlap / (params.solenoid_gain_n_per_a * max_current_a)


RENDER_FPS = 50.0
"""Target video frame rate [1/s]; the env draws every k = round(1 / (RENDER_FPS control_dt_s)) steps."""
RENDER_MODES = ("human", "rgb_array", "rgb_array_list")
"""Render modes of the single env (the batched env renders "rgb_array")."""


def frame_rate(control_dt_s: float) -> tuple[int, float]:
    """(k, fps): a frame every k control steps plays in real time at fps = 1 / (k control_dt_s)."""
    k = max(1, int(round(1.0 / (RENDER_FPS * control_dt_s))))
    return k, 1.0 / (k * control_dt_s)


@dataclass
class EpisodeDraw:
    """One episode's draws: parameters, sensors, start, reference program and noise (SI)."""

    params: ActuatorParams
    sensor: SensorModel
    x0_m: float
    kind: str
    ref: np.ndarray  # float64[program_steps + max preview + 1]
    noise: np.ndarray  # float64[program_steps + 1, 5], already times the stds


def check_options(spec: TaskSpec, options: dict | None) -> dict:
    """Validate reset options without touching any state; returns a normalized dict."""
    if options is None:
        return {}
    if not isinstance(options, dict):
        raise ValueError(f"options must be a dict, got {type(options).__name__}")
    bad = set(options) - set(OPTION_KEYS)
    if bad:
        raise ValueError(f"unknown reset option(s) {sorted(bad)}; valid: {OPTION_KEYS}")
    out: dict[str, Any] = {}
    if "params" in options:
        p = options["params"]
        if isinstance(p, ActuatorParams):
            p = p.to_dict()
        if not isinstance(p, dict):
            raise ValueError("options['params'] must be a dict {field: value} or an ActuatorParams")
        try:
            spec.nominal.replace(**p)  # field names and single-field ranges
        except (TypeError, ValueError) as exc:
            raise ValueError(f"options['params'] rejected: {exc}") from None
        out["params"] = dict(p)
    half = 0.5 * spec.nominal.stroke_m
    if "x0_m" in options:
        x0 = options["x0_m"]
        if isinstance(x0, bool) or not isinstance(x0, (int, float, np.floating)) or not -half <= x0 <= half:
            raise ValueError(f"options['x0_m'] = {x0!r} must be a number in [{-half:g}, {half:g}] m")
        out["x0_m"] = float(x0)
    if "reference" in options:
        r = options["reference"]
        if not isinstance(r, dict) or set(r) - {"kind", "values"}:
            raise ValueError("options['reference'] must be a dict with 'kind' (str) and/or 'values' (SI array)")
        if "kind" in r and r["kind"] not in KINDS:
            raise ValueError(f"options['reference']['kind'] = {r['kind']!r} unknown")
        if "values" in r:
            v = np.asarray(r["values"], dtype=np.float64).ravel()
            lo, hi = (-half, half) if spec.task == "position" else (0.0, np.inf)
            if v.size == 0 or not np.all(np.isfinite(v)) or v.min() < lo or v.max() > hi:
                raise ValueError(f"options['reference']['values'] must be non-empty, finite and in [{lo:g}, {hi:g}]")
            r = {**r, "values": v}
        out["reference"] = r
    return out


def draw_episode(spec: TaskSpec, rng: np.random.Generator, opts: dict) -> EpisodeDraw:
    """Pure given the rng state: the draws always happen in the same order and number."""
    force = spec.task == "force"
    nom = spec.nominal
    if spec.randomize:
        params = randomize_params(nom, rng, spec.ranges, contact=force)
        sensor = sample_sensor(rng, spec.ranges)
    else:
        params, sensor = nom, SensorModel()
    if "params" in opts:
        try:
            params = params.replace(**opts["params"])
        except (TypeError, ValueError) as exc:
            raise ValueError(f"options['params'] rejected with the drawn parameters: {exc}") from None
    lo, hi = spec.ref_range
    u0 = rng.uniform()
    if force:
        x0 = params.contact_position_m - spec.approach_gap_m * u0
    else:
        x0 = lo + (hi - lo) * u0
    x0 = opts.get("x0_m", x0)
    n = spec.program_steps + max(spec.preview_steps) + 1
    rk = opts.get("reference", {})
    kind, ref = sample_reference(
        rng, n, spec.control_dt_s, lo, hi, 0.0 if force else x0, spec.reference, rk.get("kind")
    )
    if "values" in rk:
        v = rk["values"][:n]
        ref = np.concatenate([v, np.full(n - v.size, v[-1])])
        kind = "custom"
    noise = rng.standard_normal((spec.program_steps + 1, 5)) * sensor.noise_std()
    return EpisodeDraw(params, sensor, float(x0), kind, ref, noise)


def next_program(spec: TaskSpec, rng: np.random.Generator, last_ref: float, sensor: SensorModel):
    """Reference and noise for the next program of a long episode (continues at last_ref)."""
    lo, hi = spec.ref_range
    n = spec.program_steps + max(spec.preview_steps) + 1
    _, ref = sample_reference(rng, n, spec.control_dt_s, lo, hi, last_ref, spec.reference)
    return ref, rng.standard_normal((spec.program_steps + 1, 5)) * sensor.noise_std()


class Batch:
    """Kernel arrays of N actuators plus the env bookkeeping (rows are episodes)."""

    def __init__(self, spec: TaskSpec, n: int, hist_rows: int):
        self.spec = spec
        self.n = n
        fields_ = spec.obs_fields()
        obs_index: list[int] = []
        obs_inv_scale: list[float] = []
        self.layout: dict[str, slice] = {}
        self.scale: dict[str, float] = {}
        for key, idx, sc in fields_:
            self.layout[key] = slice(len(obs_index), len(obs_index) + len(idx))
            self.scale[key] = float(sc)
            obs_index += idx
            obs_inv_scale += [1.0 / sc] * len(idx)
        self.obs_index = np.array(obs_index, dtype=np.int64)
        self.obs_inv_scale = np.array(obs_inv_scale)
        self.nobs = len(obs_index)
        self.offsets = np.array(spec.preview_steps, dtype=np.int64)
        self.config = spec.config_array()
        self.n_sub = spec.n_substeps
        self.h = float(spec.sim_dt_s)
        nq = len(spec.privileged_names()) if spec.include_privileged else 0
        w = spec.program_steps + max(spec.preview_steps) + 1
        self.states = np.zeros((n, L.NS))
        self.hists = np.zeros((n, hist_rows, L.NHIST))
        self.prms = np.zeros((n, L.NP))
        self.currents = np.zeros((n, 2))
        self.f_ext = np.zeros(n)
        self.diags = np.zeros((n, L.ND))
        self.ring = np.zeros((n, spec.max_latency + 2, 2))
        self.counters = np.zeros((n, K.N_CNT), dtype=np.int64)
        self.episode_values = np.zeros((n, K.N_EP + nq))
        self.refs = np.zeros((n, w))
        self.noise = np.zeros((n, spec.program_steps + 1, 5))
        self.sensor_models = np.zeros((n, K.N_SENSOR))
        self.pressure_lag = np.zeros((n, 2))
        self.obs = np.zeros((n, self.nobs), dtype=np.float32)
        self.outputs = np.zeros((n, K.N_OUT))
        self.params: list[ActuatorParams | None] = [None] * n
        self.sensors: list[SensorModel | None] = [None] * n

    def write(self, i: int, ep: EpisodeDraw) -> None:
        """Start episode ``ep`` in row i and observe it."""
        spec = self.spec
        self.states[i] = initial_state(ep.params, x0_m=ep.x0_m)
        rest_history(ep.params, self.hists[i])
        self.prms[i] = ep.params.pack()
        self.currents[i] = 0.0
        self.ring[i] = 0.0
        self.counters[i] = (0, 0, ep.sensor.latency_steps)
        self.episode_values[i] = 0.0
        if spec.include_privileged:
            vals = [getattr(ep.params, nm) for nm in spec.privileged_names()[:-1]]
            self.episode_values[i, K.N_EP :] = vals + [ep.sensor.latency_steps * spec.control_dt_s]
        self.refs[i] = ep.ref
        self.noise[i] = ep.noise
        self.sensor_models[i] = (ep.sensor.position_resolution_m, ep.sensor.lag_gain(spec.control_dt_s))
        self.params[i], self.sensors[i] = ep.params, ep.sensor
        # a zero-length advance evaluates the diagnostics (contact force) of the start state
        advance(self.states[i], self.hists[i], self.prms[i], 0.0, 0.0, 0.0, self.h, 0, self.diags[i])
        self.post(0, i)

    def post(self, step: int, i: int | None = None) -> None:
        s = slice(None) if i is None else slice(i, i + 1)
        K.post_step(
            self.states[s],
            self.diags[s],
            self.currents[s],
            self.refs[s],
            self.noise[s],
            self.sensor_models[s],
            self.pressure_lag[s],
            self.ring[s],
            self.counters[s],
            self.episode_values[s],
            self.offsets,
            self.obs_index,
            self.obs_inv_scale,
            self.config,
            step,
            self.obs[s],
            self.outputs[s],
        )

    def roll_program(self, i: int, rng: np.random.Generator) -> None:
        """Row i finished its reference program: draw the next one (long episodes only)."""
        c = self.spec.program_steps
        sensor = self.sensors[i]
        assert sensor is not None  # every row is written before it steps
        ref, noise = next_program(self.spec, rng, float(self.refs[i, c]), sensor)
        self.refs[i], self.noise[i] = ref, noise
        self.counters[i, K.CNT_STEP] = 0
