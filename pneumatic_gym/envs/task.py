"""The task configuration: :class:`TaskSpec`, the one place that types, defaults and
documents the env arguments, and what follows from it (observation layout, kernel config).

The per-episode draw is :mod:`.episode`, the N-row array state :mod:`.batch`, the render
constants :mod:`.render`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import MISSING, dataclass, field, fields
from functools import cached_property
from typing import Any

import numpy as np

from ..integrator import DEFAULT_DT_S
from ..params import ActuatorParams
from ..physics.friction import warn_if_not_passive
from ..safety.limits import Limits
from ..state import history_length
from . import kernels as K
from .randomization import (
    RANDOMIZED_FIELDS,
    RandomizationRanges,
    least_passive_corner,
    max_tube_length_m,
    privileged_scales,
    ranges_from_dict,
    ranges_profile,
)
from .references import ReferenceConfig
from .rewards import AIR_REFERENCE_FLOW_KG_PER_S, RewardWeights

TASKS = ("position", "force")
VELOCITY_SCALE_M_PER_S = 2.0
TEMPERATURE_SCALE_K = 300.0
OBS_BOUND = 10.0


def _positive(name, v, unit):
    if (
        isinstance(v, bool)
        or not isinstance(v, (int, float, np.floating, np.integer))
        or not math.isfinite(v)
        or v <= 0
    ):
        raise ValueError(f"{name} = {v!r} must be a finite number > 0 [{unit}]")
    return float(v)


def _is_number(v) -> bool:
    """A finite real number (a bool is not one: True would silently read as 1)."""
    return (
        not isinstance(v, (bool, np.bool_))
        and isinstance(v, (int, float, np.integer, np.floating))
        and math.isfinite(v)
    )


def _check_types(spec) -> None:
    """Every bool / int / float field is of its annotated type, before any value is used: a
    string would otherwise pass where truthiness is read (``randomize="False"`` is True)."""
    for f in fields(spec):
        v = getattr(spec, f.name)
        if f.type == "bool" and not isinstance(v, (bool, np.bool_)):
            raise ValueError(f"{f.name} = {v!r}: expected a bool (True or False), got {type(v).__name__}")
        if f.type == "float" and not _is_number(v):
            raise ValueError(f"{f.name} = {v!r}: expected a finite number (float), got {type(v).__name__}")
        if f.type == "int" and not (_is_number(v) and isinstance(v, (int, np.integer))):
            raise ValueError(f"{f.name} = {v!r}: expected an integer, got {type(v).__name__}")
    if not isinstance(spec.preview_steps, (Sequence, np.ndarray)) or isinstance(spec.preview_steps, str):
        raise ValueError(f"preview_steps = {spec.preview_steps!r}: expected a sequence of integers >= 1")
    steps = tuple(spec.preview_steps)
    if not steps or any(isinstance(p, (bool, np.bool_)) or not isinstance(p, (int, np.integer)) for p in steps):
        raise ValueError(f"preview_steps = {spec.preview_steps!r}: expected a non-empty sequence of integers >= 1")
    force = spec.force_range_n
    if not isinstance(force, (Sequence, np.ndarray)) or isinstance(force, str) or len(force) != 2:
        raise ValueError(f"force_range_n = {force!r}: expected a pair (lo, hi) of numbers [N]")
    if not all(_is_number(x) for x in force):
        raise ValueError(f"force_range_n = {force!r}: expected a pair (lo, hi) of finite numbers [N]")


def _resolve_forms(spec) -> None:
    """``ranges``, ``reference`` and ``nominal_params`` from their plain forms: None (the default),
    the JSON dict of ``EnvSpec.to_json`` (train.py --randomization, config.yaml) or a name (a
    randomization profile of ``RANGE_PROFILES``, a preset of ``ActuatorParams.preset``)."""
    if spec.ranges is None:
        object.__setattr__(spec, "ranges", RandomizationRanges())
    elif isinstance(spec.ranges, Mapping):
        object.__setattr__(spec, "ranges", ranges_from_dict(dict(spec.ranges)))
    elif isinstance(spec.ranges, str):
        object.__setattr__(spec, "ranges", ranges_profile(spec.ranges))
    if isinstance(spec.reference, Mapping) or spec.reference is None:
        object.__setattr__(spec, "reference", _from_json(ReferenceConfig, spec.reference))
    if isinstance(spec.nominal_params, Mapping):
        object.__setattr__(spec, "nominal_params", ActuatorParams.from_dict(spec.nominal_params))
    elif isinstance(spec.nominal_params, str):
        object.__setattr__(spec, "nominal_params", ActuatorParams.preset(spec.nominal_params))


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
    ranges: RandomizationRanges = _arg(
        None, 'randomization ranges, or a profile name: "default", "rig", "rig2"', factory=RandomizationRanges
    )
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
    nominal_params: ActuatorParams | None = _arg(
        None, 'nominal actuator, or a preset name ("paper", "rig", "rig2"); None = ActuatorParams.paper()'
    )
    cost_limits: Limits | None = _arg(
        None,
        'safety cost in info ("cost", "cost_<part>"): None = off; True = Limits of the nominal actuator; '
        "a Limits, a dict of limits or a limits file",
    )

    def __post_init__(self):
        _check_types(self)
        _resolve_forms(self)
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
        if any(p < 1 for p in self.preview_steps):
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
        limits = Limits.resolve(self.cost_limits, nom, self.control_dt_s, self.max_current_a)
        object.__setattr__(self, "cost_limits", limits)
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
    """The env kwargs -> :class:`TaskSpec` (unknown names raise ``TypeError``). Warns
    (:class:`~pneumatic_gym.AccuracyWarning`) when ``sim_dt_s`` is too large for the nominal plant,
    by :func:`pneumatic_gym.simulate.check_step` (cached per plant and step, so once per process for
    the default; the per-episode draws of the randomization are not checked)."""
    from ..simulate import check_step

    spec = TaskSpec(**kwargs)
    check_step(spec.nominal, spec.sim_dt_s)
    return spec


def check_episode(spec: TaskSpec, params: ActuatorParams, pinned: bool) -> None:
    """The per-episode accuracy check of both envs (never changes a draw or a number): warns
    (:class:`~pneumatic_gym.AccuracyWarning`, naming the parameters and an adequate ``sim_dt_s``)
    where :func:`pneumatic_gym.accuracy.episode_report` finds ``sim_dt_s`` too large for the
    episode's plant (tens of microseconds); a plant with pinned parameters (``reset(options={"params":
    ...})``) and no randomization is the same every episode, so it also gets
    :func:`pneumatic_gym.simulate.check_step` (cached per plant: tens of ms once)."""
    import warnings

    from ..accuracy import AccuracyWarning, episode_report
    from ..simulate import check_step

    rep = episode_report(params, spec.sim_dt_s)
    if rep.inaccurate:
        warnings.warn(AccuracyWarning(rep.message("env reset (sim_dt_s)"), rep), stacklevel=3)
    elif pinned and not spec.randomize:
        check_step(params, spec.sim_dt_s)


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
