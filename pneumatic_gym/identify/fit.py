"""Fit parameters to logs: output-error trajectory fit, global search, local polish, uncertainty.

The simulation replays each log's currents from its first sample (position, and the
pressures where logged; ambient otherwise) and is compared with the log:
position residuals in % of the stroke, pressure residuals in % of p_sup, so 1 unit is
~1.9 mm or ~7 kPa for the ``paper`` actuator. The search runs on fit coordinates:
the logarithm of a field whose search box is positive (a relative scale: friction, areas,
coefficients span decades) and the field itself otherwise (e.g. a load mass from 0 kg).

1. Global (:func:`global_stage`): scipy ``differential_evolution`` (seeded, Latin hypercube, the base point in
   the population), the whole population simulated as one batch per generation.
2. Local (:func:`polish`): scipy ``least_squares`` (trust-region reflective, bounded) on the residual
   vector, its forward-difference Jacobian simulated as one batch.
3. Uncertainty (:func:`covariance`): Gauss-Newton covariance ``s^2 (J^T J)^-1`` at the optimum, ``s^2`` the
   residual variance inflated by the residuals' integrated autocorrelation time (samples
   at 1 kHz are not independent); a field is *not identifiable* from these logs when its
   relative std exceeds 50 % or it correlates beyond 0.95 with another fitted field.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.optimize import differential_evolution, least_squares

from ..params import ISO_CONDUCTANCE_OF, PARAMETER_TABLE, ActuatorParams
from .logs import Log
from .sim import replay_log

DEFAULT_FIT: tuple[str, ...] = (
    # friction: seal-specific, changes with wear and lubrication
    "coulomb_friction_n",
    "static_friction_n",
    "viscous_friction_n_s_per_m",
    "stribeck_velocity_m_per_s",
    "bristle_stiffness_n_per_m",
    "bristle_damping_n_s_per_m",
    # leaks: no datasheet gives them
    "piston_seal_leak_area_m2",
    "rod_seal_leak_area_m2",
    # valves: effective discharge coefficients and spool dynamics (the datasheet gives a flow rate, not these)
    "inlet_discharge_coeff",
    "exhaust_discharge_coeff",
    "spool_damping_n_s_per_m",
    "solenoid_gain_n_per_a",
    # volumes and masses: fittings and ports add dead volume; the payload often is not weighed
    "dead_volume_1_m3",
    "dead_volume_2_m3",
    "load_mass_kg",
    # pipe: the tube as mounted (its length sets the transport delay)
    "tube_length_m",
)
"""Fields fitted by default: those a user cannot read off a datasheet or a tape measure.
Left out: geometry (bore, rod, stroke, port), gas and supply data (measured or known),
the spool mass and spring (only their ratio to damping and gain matters and those are
fitted), wall heat transfer and tube diameter (second-order effects on these logs)."""

SEARCH_BOXES: dict[str, tuple[float, float]] = {
    "coulomb_friction_n": (0.1, 10.0),
    "static_friction_n": (0.1, 15.0),
    "viscous_friction_n_s_per_m": (0.5, 50.0),
    "stribeck_velocity_m_per_s": (1e-3, 0.05),
    "bristle_stiffness_n_per_m": (3e4, 3e6),
    "bristle_damping_n_s_per_m": (10.0, 3000.0),
    "piston_seal_leak_area_m2": (1e-10, 1e-7),
    "rod_seal_leak_area_m2": (1e-11, 1e-7),
    "inlet_discharge_coeff": (0.003, 0.3),
    "exhaust_discharge_coeff": (0.003, 0.3),
    "spool_damping_n_s_per_m": (5.0, 300.0),
    "solenoid_gain_n_per_a": (3.0, 40.0),
    "dead_volume_1_m3": (1e-7, 1e-5),
    "dead_volume_2_m3": (1e-7, 1e-5),
    "load_mass_kg": (0.0, 3.0),
    "tube_length_m": (0.05, 3.0),
    # the physical options (docs/model.md), fitted when asked for or when the base switches them on
    "inlet_sonic_conductance_m3_per_s_pa": (1e-10, 3e-8),
    "exhaust_sonic_conductance_m3_per_s_pa": (1e-10, 3e-8),
    "inlet_critical_pressure_ratio": (0.1, 0.6),
    "exhaust_critical_pressure_ratio": (0.1, 0.6),
    "spool_offset_m": (-3e-4, 3e-4),
    "solenoid_hysteresis_a": (0.0, 0.2),
    "coil_time_constant_s": (0.0, 0.02),
}
"""Plausible search boxes [SI] of the default fields and of the option fields (inside the
parameter table's ranges); another field gets base / 5 .. base * 5 clipped to its table
range, or ``bounds=``."""

SWITCHES = ("tube_model", "valve_flow_model", "tube_volume_in_chamber")
"""Model switches (0 or 1): chosen in the base parameter set, never fitted."""


def default_fit(base: ActuatorParams) -> tuple[str, ...]:
    """:data:`DEFAULT_FIT` for ``base``: with the ISO 6358 valve form switched on, its sonic
    conductances and critical ratios take the place of the discharge coefficients (which then
    act on nothing)."""
    if base.valve_flow_model != 1.0:
        return DEFAULT_FIT
    out: list[str] = []
    for n in DEFAULT_FIT:
        if n in ISO_CONDUCTANCE_OF:  # C and b of the same path
            out.extend((ISO_CONDUCTANCE_OF[n], n.replace("discharge_coeff", "critical_pressure_ratio")))
        else:
            out.append(n)
    return tuple(out)


REL_STD_LIMIT = 0.5
CORR_LIMIT = 0.95
FAULT_COST = 1e12


@dataclass
class FieldResult:
    name: str
    base: float
    value: float
    lo: float
    hi: float
    std: float  # 1-sigma [SI]
    rel_std: float  # std / |value|
    max_corr: float  # largest |correlation| with another fitted field
    corr_with: str
    verdict: str


@dataclass
class FitResult:
    params: ActuatorParams
    fields: list[FieldResult]
    cost_global: float
    cost_final: float
    rms: list[dict]  # per log: name, x_mm, p1_pct, p2_pct (RMS; pressure as % of p_sup)
    correlation: np.ndarray
    seconds_global: float
    seconds_local: float
    evaluations: int
    settings: dict = field(default_factory=dict)


def search_box(name: str, base: ActuatorParams, bounds: dict | None = None) -> tuple[float, float]:
    """(lo, hi) [SI] of a fitted field: ``bounds`` > SEARCH_BOXES > base x [1/5, 5]; inside the table range."""
    if name not in PARAMETER_TABLE:
        raise ValueError(f"fit field {name!r} is not an ActuatorParams field; valid: {sorted(PARAMETER_TABLE)}")
    if name in SWITCHES:
        raise ValueError(f"fit field {name!r} is a model switch (0 or 1), not a fittable parameter: set it in the base")
    spec = PARAMETER_TABLE[name]
    if bounds and name in bounds:
        lo, hi = bounds[name]
    elif name in SEARCH_BOXES:
        lo, hi = SEARCH_BOXES[name]
    else:
        b = getattr(base, name)
        if b <= 0:
            raise ValueError(f"fit field {name!r}: base value {b:g} gives no relative box; pass bounds {name}=LO:HI")
        lo, hi = b / 5, b * 5
    t_lo = spec.lo * (1 + 1e-9) + 1e-300 if spec.lo_open else spec.lo
    lo, hi = max(lo, t_lo), min(hi, spec.hi)
    if not lo < hi:
        raise ValueError(
            f"fit field {name!r}: empty search box [{lo:g}, {hi:g}] {spec.unit} inside the valid "
            f"range of the parameter table"
        )
    return float(lo), float(hi)


class Problem:
    """Residuals of fitted fields on logs; candidates are rows of fit coordinates."""

    def __init__(
        self,
        logs: list[Log],
        base: ActuatorParams,
        names: list[str],
        bounds: dict | None = None,
        delay_samples: int = 0,
        parallel: bool = False,
    ):
        self.logs, self.base, self.names = logs, base, list(names)
        self.delay, self.parallel = int(delay_samples), parallel
        boxes = [search_box(n, base, bounds) for n in self.names]
        self.box = np.array(boxes)
        self.log_scale = self.box[:, 0] > 0
        self.lo = np.where(self.log_scale, np.log(np.maximum(self.box[:, 0], 1e-300)), self.box[:, 0])
        self.hi = np.where(self.log_scale, np.log(self.box[:, 1]), self.box[:, 1])
        self.evaluations = 0

    def to_values(self, theta: np.ndarray) -> np.ndarray:
        th = np.clip(theta, self.lo, self.hi)
        return np.where(self.log_scale, np.exp(th), th)

    def to_theta(self, values: np.ndarray) -> np.ndarray:
        v = np.clip(values, self.box[:, 0], self.box[:, 1])
        return np.where(self.log_scale, np.log(np.maximum(v, 1e-300)), v)

    def params(self, theta: np.ndarray) -> ActuatorParams:
        d = dict(zip(self.names, map(float, self.to_values(theta))))
        fs, fc = (
            d.get("static_friction_n", self.base.static_friction_n),
            d.get("coulomb_friction_n", self.base.coulomb_friction_n),
        )
        if "static_friction_n" in d or "coulomb_friction_n" in d:
            d["static_friction_n"] = max(fs, fc)  # F_s >= F_c: project instead of rejecting the candidate
        return self.base.replace(**d)

    def residuals(self, thetas: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(residuals (M, m), fault flags (M,)) of M candidates (rows of fit coordinates)."""
        thetas = np.atleast_2d(thetas)
        ps = [self.params(th) for th in thetas]
        self.evaluations += len(ps)
        out, faults = [], np.zeros(len(ps), dtype=bool)
        for log in self.logs:
            r = replay_log(ps, log, parallel=self.parallel)
            faults |= r.fault != 0
            out.append(_log_residuals(log, r, self.base, self.delay))
        return np.concatenate(out, axis=1), faults

    def cost(self, thetas: np.ndarray) -> np.ndarray:
        r, faults = self.residuals(thetas)
        return np.mean(r**2, axis=1) + FAULT_COST * faults


def _shift(sim: np.ndarray, d: int) -> np.ndarray:
    """sim delayed by d samples along the last axis (the first value repeated)."""
    if d <= 0:
        return sim
    return np.concatenate([np.repeat(sim[..., :1], d, axis=-1), sim[..., :-d]], axis=-1)


def _log_residuals(log: Log, r, base: ActuatorParams, delay: int) -> np.ndarray:
    """(M, m) residuals of one log: x in % of stroke, then p1, p2 in % of p_sup if logged."""
    parts = [100.0 * (_shift(r.x, delay) - log.x_m) / base.stroke_m]
    if log.has_pressures:
        for sim, meas in ((r.p1, log.p1_pa), (r.p2, log.p2_pa)):
            parts.append(100.0 * (_shift(sim, delay) - meas) / base.supply_pressure_pa)
    return np.concatenate(parts, axis=1)


def rms_errors(log: Log, params: ActuatorParams, delay_samples: int = 0) -> dict:
    """RMS of the replay error on one log: position [mm], pressures [% of p_sup]."""
    r = replay_log([params], log)
    out = {
        "name": log.name,
        "duration_s": log.duration_s,
        "x_mm": 1e3 * float(np.sqrt(np.mean((_shift(r.x, delay_samples)[0] - log.x_m) ** 2))),
    }
    for k, meas in (("p1", log.p1_pa), ("p2", log.p2_pa)):
        sim = _shift(getattr(r, k), delay_samples)[0]
        out[f"{k}_pct"] = (
            None if meas is None else 100.0 * float(np.sqrt(np.mean((sim - meas) ** 2))) / params.supply_pressure_pa
        )
    return out


def _autocorr_time(r: np.ndarray) -> float:
    """Integrated autocorrelation time [samples] of a residual series (sum of rho_k up to its first zero)."""
    r = r - r.mean()
    n = len(r)
    f = np.fft.rfft(r, 2 * n)
    ac = np.fft.irfft(f * np.conj(f))[:n]
    ac = ac / ac[0] if ac[0] > 0 else ac
    stop = np.flatnonzero(ac <= 0)
    k = stop[0] if stop.size else n
    return float(max(1.0, 1.0 + 2.0 * ac[1:k].sum()))


def jacobian(prob: Problem, theta: np.ndarray, r0: np.ndarray, step: float = 1e-2) -> np.ndarray:
    """Forward-difference Jacobian (m, d) in fit coordinates, all d perturbations as one batch;
    the step goes inward at an upper bound."""
    d = len(theta)
    h = np.where(prob.log_scale, step, step * (prob.hi - prob.lo))
    h = np.where(theta + h > prob.hi, -h, h)
    th = np.tile(theta, (d, 1)) + np.diag(h)
    rs, _ = prob.residuals(th)
    return ((rs - r0[None, :]) / h[:, None]).T


@dataclass(frozen=True)
class FitSettings:
    """How :func:`fit` searches; every field is a keyword of :func:`fit` too."""

    bounds: dict | None = None
    """{field: (lo, hi)} [SI] search boxes replacing :func:`search_box`'s"""
    seed: int = 0
    """seed of the differential evolution: the fit is reproducible"""
    maxiter: int = 30
    """DE generations (0: no global stage, polish from the base)"""
    popsize: int = 48
    """DE population size: candidates per generation, simulated as one batch"""
    polish_nfev: int = 30
    """residual evaluations of least_squares"""
    global_seconds: float | None = 6.0
    """the global stage fits only the first this many seconds of each log (None: all): 4x cheaper
    on 20 s logs, and the designed excitation repeats every 5 s, so the head holds every kind of
    excitation; the polish and the uncertainty use the whole logs"""
    delay_samples: int = 0
    """known sensor delay [samples]: the simulation is shifted by it before the comparison"""
    parallel: bool = False
    """numba-parallel batches"""
    verbose: bool = False
    """print the DE generations"""

    def __post_init__(self):
        for name, lo in (("seed", 0), ("maxiter", 0), ("popsize", 1), ("polish_nfev", 1)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < lo:
                raise ValueError(f"fit: {name} = {v!r}: valid integers >= {lo}")
        g = self.global_seconds
        if g is not None and not (isinstance(g, (int, float)) and math.isfinite(g) and g > 0):
            raise ValueError(f"fit: global_seconds = {g!r}: valid a finite number of seconds > 0, or None (all)")


def fit(
    logs: list[Log],
    base: ActuatorParams | None = None,
    names: list[str] | tuple[str, ...] | None = None,
    settings: FitSettings | None = None,
    **overrides: Any,
) -> FitResult:
    """Identify ``names`` (default :func:`default_fit` of the base) from ``logs`` starting from
    ``base`` (default ``paper``), searching as ``settings`` says; ``overrides`` replace fields of
    the settings (``fit(logs, maxiter=0)`` is ``fit(logs, settings=FitSettings(maxiter=0))``)."""
    s = dataclasses.replace(settings or FitSettings(), **overrides)
    base = ActuatorParams.paper() if base is None else base
    names = list(default_fit(base) if names is None else names)
    _check_logs(logs, s.delay_samples)
    prob = Problem(list(logs), base, names, s.bounds, s.delay_samples, s.parallel)
    heads = [lg if s.global_seconds is None else lg.head(s.global_seconds) for lg in logs]
    glob = Problem(heads, base, names, s.bounds, s.delay_samples, s.parallel)
    theta0 = prob.to_theta(np.array([getattr(base, n) for n in prob.names]))
    t0 = time.time()
    cost_base = float(prob.cost(theta0[None])[0])
    best, cost_global = global_stage(glob, theta0, s, t0)
    t1 = time.time()
    ls = polish(prob, best, s.polish_nfev)
    J = jacobian(prob, ls.x, ls.fun)
    t2 = time.time()
    fields_out, corr = _uncertainty(prob, ls.x, ls.fun, J, len(prob.names))
    params = prob.params(ls.x)
    return FitResult(
        params=params,
        fields=fields_out,
        cost_global=cost_global,
        cost_final=float(np.mean(ls.fun**2)),
        rms=[rms_errors(lg, params, s.delay_samples) for lg in logs],
        correlation=corr,
        seconds_global=t1 - t0,
        seconds_local=t2 - t1,
        evaluations=prob.evaluations + glob.evaluations,
        settings=_settings_record(prob, logs, s, cost_base, str(ls.message)),
    )


def _check_logs(logs: list[Log], delay_samples: int) -> None:
    if not logs:
        raise ValueError("fit: no logs")
    shortest = min(len(lg.t_s) for lg in logs)
    if not 0 <= delay_samples < shortest // 2:
        raise ValueError(f"delay_samples = {delay_samples!r}: valid [0, {shortest // 2 - 1}] samples")


def global_stage(glob: Problem, theta0: np.ndarray, s: FitSettings, t0: float) -> tuple[np.ndarray, float]:
    """(best fit coordinates, their cost on the logs' heads): differential evolution over the
    search box with the base point ``theta0`` in its population; the base wins if DE finds nothing
    better (and when ``s.maxiter`` is 0)."""
    best, cost = theta0, float(glob.cost(theta0[None])[0])
    if s.maxiter <= 0:
        return best, cost
    gen = [0]

    def cb(*_a, **_k):
        gen[0] += 1
        if s.verbose:
            print(f"  DE gen {gen[0]:3d}  evaluations {glob.evaluations:6d}  {time.time() - t0:6.1f} s", flush=True)

    de = differential_evolution(
        lambda th: glob.cost(th.T),
        bounds=list(zip(glob.lo, glob.hi)),
        seed=s.seed,
        maxiter=s.maxiter,
        popsize=max(1, int(math.ceil(s.popsize / len(glob.names)))),  # scipy's popsize is per dimension
        init="latinhypercube",
        x0=theta0,
        mutation=(0.5, 1.0),
        recombination=0.7,
        polish=False,
        tol=0.0,
        vectorized=True,
        updating="deferred",
        callback=cb,
    )
    if de.fun < cost:
        best, cost = de.x, float(de.fun)
    return best, cost


def polish(prob: Problem, start: np.ndarray, max_nfev: int):
    """scipy ``least_squares`` (trust-region reflective, bounded) from ``start`` on the whole logs;
    the Jacobian at a point reuses the residuals just computed there."""
    cache = {}

    def fun(th):
        r, _ = prob.residuals(th[None])
        cache["x"], cache["r"] = th.copy(), r[0]
        return r[0]

    def jac(th):
        r0 = cache["r"] if "x" in cache and np.array_equal(cache["x"], th) else fun(th)
        return jacobian(prob, th, r0)

    return least_squares(
        fun,
        np.clip(start, prob.lo, prob.hi),
        jac=jac,
        bounds=(prob.lo, prob.hi),
        method="trf",
        x_scale=1.0,
        max_nfev=max_nfev,
        xtol=1e-6,
        ftol=1e-8,
    )


def _settings_record(prob: Problem, logs: list[Log], s: FitSettings, cost_base: float, message: str) -> dict:
    """What fit.json and report.md record of the settings."""
    return dict(
        fields=prob.names,
        seed=s.seed,
        maxiter=s.maxiter,
        popsize=s.popsize,
        global_seconds=s.global_seconds,
        polish_nfev=s.polish_nfev,
        delay_samples=s.delay_samples,
        logs=[lg.name for lg in logs],
        base_cost=cost_base,
        least_squares=message,
    )


def covariance(r: np.ndarray, J: np.ndarray, d: int) -> tuple[np.ndarray, np.ndarray]:
    """(covariance (d, d) of the fit coordinates, their 1-sigma): ``s^2 (J^T J)^-1``, ``s^2`` the
    residual variance inflated by the residuals' autocorrelation time."""
    m = len(r)
    tau = _autocorr_time(r)
    s2 = float(r @ r) / max(1, m - d) * tau
    # inverse of J^T J with its eigenvalues floored (not cut, as pinv would): a direction the logs do
    # not constrain gets a huge variance instead of none
    lam, vec = np.linalg.eigh(J.T @ J)
    lam = np.maximum(lam, 1e-12 * max(float(lam.max()), 1e-300))
    cov = s2 * (vec / lam) @ vec.T
    return cov, np.sqrt(np.maximum(np.diag(cov), 0.0))


def _verdict(prob: Problem, theta, i: int, rel: float, mc: float, j: int, corr_ij: float) -> str:
    span = prob.hi[i] - prob.lo[i]
    if min(theta[i] - prob.lo[i], prob.hi[i] - theta[i]) < 1e-3 * span:
        return "at the search bound: widen it, or the logs do not constrain it"
    if rel > REL_STD_LIMIT:
        return "not identifiable from these logs (relative std > 50 %)"
    if mc > CORR_LIMIT:
        return f"not separable from {prob.names[j]} (correlation {corr_ij:+.2f}): only their combination"
    return "identifiable"


def _uncertainty(prob: Problem, theta, r, J, d):
    """(one FieldResult per fitted field, correlation matrix) at the optimum ``theta``."""
    cov, std_th = covariance(r, J, d)
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(std_th, std_th)
    corr = np.nan_to_num(corr)
    values = prob.to_values(theta)
    saved = prob.params(theta)  # what params.json holds (F_s projected onto F_s >= F_c)
    out = []
    for i, name in enumerate(prob.names):
        v = float(values[i])
        std = v * std_th[i] if prob.log_scale[i] else std_th[i]  # d(value) = value d(log value)
        rel = std / abs(v) if v != 0 else math.inf
        c = np.abs(corr[i]).copy()
        c[i] = 0.0
        j = int(np.argmax(c)) if d > 1 else 0
        mc = float(c[j]) if d > 1 else 0.0
        verdict = _verdict(prob, theta, i, rel, mc, j, corr[i, j])
        v_saved = float(getattr(saved, name))
        if v_saved != v:
            verdict += f"; the fit's value {v:.4g} was raised to F_c (F_s >= F_c)"
        out.append(
            FieldResult(
                name,
                float(getattr(prob.base, name)),
                v_saved,
                float(prob.box[i, 0]),
                float(prob.box[i, 1]),
                float(std),
                float(rel),
                mc,
                prob.names[j] if d > 1 else "",
                verdict,
            )
        )
    return out, corr
