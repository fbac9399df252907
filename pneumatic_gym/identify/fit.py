"""Fit parameters to logs: output-error trajectory fit, global search, local polish, uncertainty.

The simulation replays each log's currents from its first sample (position, and the
pressures where logged; ambient otherwise) and is compared with the log:
position residuals in % of the stroke, pressure residuals in % of p_sup, so 1 unit is
~1.9 mm or ~7 kPa for the ``paper`` actuator. The search runs on fit coordinates:
the logarithm of a field whose search box is positive (a relative scale: friction, areas,
coefficients span decades) and the field itself otherwise (e.g. a load mass from 0 kg).

1. Global: scipy ``differential_evolution`` (seeded, Latin hypercube, the base point in
   the population), the whole population simulated as one batch per generation.
2. Local: scipy ``least_squares`` (trust-region reflective, bounded) on the residual
   vector, its forward-difference Jacobian simulated as one batch.
3. Uncertainty: Gauss-Newton covariance ``s^2 (J^T J)^-1`` at the optimum, ``s^2`` the
   residual variance inflated by the residuals' integrated autocorrelation time (samples
   at 1 kHz are not independent); a field is *not identifiable* from these logs when its
   relative std exceeds 50 % or it correlates beyond 0.95 with another fitted field.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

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


def fit(
    logs: list[Log],
    base: ActuatorParams | None = None,
    names: list[str] | tuple[str, ...] | None = None,
    *,
    bounds: dict | None = None,
    seed: int = 0,
    maxiter: int = 30,
    popsize: int = 48,
    polish_nfev: int = 30,
    global_seconds: float | None = 6.0,
    delay_samples: int = 0,
    parallel: bool = False,
    verbose: bool = False,
) -> FitResult:
    """Identify ``names`` (default :func:`default_fit` of the base) from ``logs`` starting from
    ``base`` (default ``paper``).

    maxiter: DE generations (0: no global stage, polish from ``base``); popsize: DE
    population size (candidates per generation, one batch); polish_nfev: residual
    evaluations of least_squares; global_seconds: the global stage fits only the first
    this many seconds of each log (None: all), 4x cheaper on 20 s logs, and the
    designed excitation repeats every 5 s, so the head holds every kind of excitation;
    the polish and the uncertainty use the whole logs. seed makes the fit reproducible.
    """
    base = ActuatorParams.paper() if base is None else base
    names = default_fit(base) if names is None else names
    if not logs:
        raise ValueError("fit: no logs")
    shortest = min(len(lg.t_s) for lg in logs)
    if not 0 <= delay_samples < shortest // 2:
        raise ValueError(f"delay_samples = {delay_samples!r}: valid [0, {shortest // 2 - 1}] samples")
    prob = Problem(list(logs), base, list(names), bounds, delay_samples, parallel)
    heads = [lg if global_seconds is None else lg.head(global_seconds) for lg in logs]
    glob = Problem(heads, base, list(names), bounds, delay_samples, parallel)
    d = len(prob.names)
    theta0 = prob.to_theta(np.array([getattr(base, n) for n in prob.names]))
    t0 = time.time()
    cost_base = float(prob.cost(theta0[None])[0])
    best = theta0
    cost_global = float(glob.cost(theta0[None])[0])
    if maxiter > 0:
        gen = [0]

        def cb(*_a, **_k):
            gen[0] += 1
            if verbose:
                print(f"  DE gen {gen[0]:3d}  evaluations {glob.evaluations:6d}  {time.time() - t0:6.1f} s", flush=True)

        de = differential_evolution(
            lambda th: glob.cost(th.T),
            bounds=list(zip(prob.lo, prob.hi)),
            seed=seed,
            maxiter=maxiter,
            popsize=max(1, int(math.ceil(popsize / d))),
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
        if de.fun < cost_global:
            best, cost_global = de.x, float(de.fun)
    t1 = time.time()
    cache = {}

    def fun(th):
        r, _ = prob.residuals(th[None])
        cache["x"], cache["r"] = th.copy(), r[0]
        return r[0]

    def jac(th):
        r0 = cache["r"] if "x" in cache and np.array_equal(cache["x"], th) else fun(th)
        return jacobian(prob, th, r0)

    ls = least_squares(
        fun,
        np.clip(best, prob.lo, prob.hi),
        jac=jac,
        bounds=(prob.lo, prob.hi),
        method="trf",
        x_scale=1.0,
        max_nfev=polish_nfev,
        xtol=1e-6,
        ftol=1e-8,
    )
    theta = ls.x
    r = ls.fun
    J = jacobian(prob, theta, r)
    t2 = time.time()
    fields_out, corr = _uncertainty(prob, theta, r, J, d)
    params = prob.params(theta)
    return FitResult(
        params=params,
        fields=fields_out,
        cost_global=cost_global,
        cost_final=float(np.mean(r**2)),
        rms=[rms_errors(lg, params, delay_samples) for lg in logs],
        correlation=corr,
        seconds_global=t1 - t0,
        seconds_local=t2 - t1,
        evaluations=prob.evaluations + glob.evaluations,
        settings=dict(
            fields=prob.names,
            seed=seed,
            maxiter=maxiter,
            popsize=popsize,
            global_seconds=global_seconds,
            polish_nfev=polish_nfev,
            delay_samples=delay_samples,
            logs=[lg.name for lg in logs],
            base_cost=cost_base,
            least_squares=str(ls.message),
        ),
    )


def _uncertainty(prob: Problem, theta, r, J, d):
    m = len(r)
    tau = _autocorr_time(r)
    s2 = float(r @ r) / max(1, m - d) * tau
    # inverse of J^T J with its eigenvalues floored (not cut, as pinv would): a direction the logs do
    # not constrain gets a huge variance instead of none
    lam, vec = np.linalg.eigh(J.T @ J)
    lam = np.maximum(lam, 1e-12 * max(float(lam.max()), 1e-300))
    cov = s2 * (vec / lam) @ vec.T
    std_th = np.sqrt(np.maximum(np.diag(cov), 0.0))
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
        span = prob.hi[i] - prob.lo[i]
        if min(theta[i] - prob.lo[i], prob.hi[i] - theta[i]) < 1e-3 * span:
            verdict = "at the search bound: widen it, or the logs do not constrain it"
        elif rel > REL_STD_LIMIT:
            verdict = "not identifiable from these logs (relative std > 50 %)"
        elif mc > CORR_LIMIT:
            verdict = f"not separable from {prob.names[j]} (correlation {corr[i, j]:+.2f}): only their combination"
        else:
            verdict = "identifiable"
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
