"""The per-episode draw, pure given the rng: reset options -> :class:`EpisodeDraw`
(parameters, sensors, start, reference program, noise), and the next program of a long episode."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..params import ActuatorParams
from .randomization import SensorModel, randomize_params, sample_sensor, stop_draws
from .references import KINDS, sample_reference
from .task import TaskSpec

OPTION_KEYS = ("params", "reference", "x0_m")
"""The reset options of both envs."""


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
    if spec.randomize:  # the bumper last: every draw above is the profile's without stop ranges
        params = _with_stops(params, nom, rng, spec, opts)
    return EpisodeDraw(params, sensor, float(x0), kind, ref, noise)


def _with_stops(params: ActuatorParams, nom: ActuatorParams, rng, spec: TaskSpec, opts: dict) -> ActuatorParams:
    """``params`` with the compliant stops drawn (none without stop ranges), unless the reset
    pins a stop field (then the pinned stop stays whole: a drawn damping on a pinned rigid stop
    would be invalid)."""
    stops = stop_draws(nom, rng, spec.ranges, params.piston_mass_kg + params.load_mass_kg)
    pinned = opts.get("params", {})
    if not stops or any(k in pinned for k in ("stop_stiffness_n_per_m", "stop_damping_n_s_per_m")):
        return params
    return params.replace(**stops)


def next_program(spec: TaskSpec, rng: np.random.Generator, last_ref: float, sensor: SensorModel):
    """Reference and noise for the next program of a long episode (continues at last_ref)."""
    lo, hi = spec.ref_range
    n = spec.program_steps + max(spec.preview_steps) + 1
    _, ref = sample_reference(rng, n, spec.control_dt_s, lo, hi, last_ref, spec.reference)
    return ref, rng.standard_normal((spec.program_steps + 1, 5)) * sensor.noise_std()
