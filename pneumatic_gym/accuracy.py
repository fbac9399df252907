"""Accuracy guard of the fixed-step integrator: it warns, it never changes the numbers.

A fixed step suits some parameters and not others. LuGre bristles of 1e9 N/m damped at 1e6
N s/m take the rod off the converged solution by tens of mm at the default step, with no
fault. So :func:`pneumatic_gym.simulate` integrates a *check run* next to the trajectory it
returns: the same inputs at a quarter of the step, with the local refinement scaled so that
every substep shrinks alike (``integrator.advance(..., refine_scale=4)``; a plain smaller step
does not shrink a refined substep, because the refinement sizes that substep by the local
error). For a second-order method the returned run's error is then about
(16/15) |y(h) - y(h/4)| (Richardson). Where that estimate exceeds ``TOL_X_M`` in the rod position or ``TOL_P_REL``
of the supply pressure (of the pressure, above p_sup) in a chamber pressure, or where the bristle deflection leaves the
bound |z| <= F_s / sigma_0 that the exact LuGre solution keeps (``BRISTLE_BOUND``), the
result is an :class:`AccuracyWarning` (or :class:`AccuracyError`) naming the estimate, the
fastest time scales of the parameters against the paper preset's at the default step, and a
step that should be adequate. docs/numerics.md#accuracy-guard has its measured behaviour.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from . import layout as L
from .params import ActuatorParams

TOL_X_M = 1e-3
"""Largest estimated rod-position error [m] that passes silently."""
TOL_P_REL = 0.01
"""Largest estimated chamber-pressure error that passes silently, as a fraction of the supply
pressure, or of the pressure itself where a compression takes it above p_sup: the paper's
pressurized 250 N hit (l) peaks at 19 MPa, where the default step is 9.7 kPa off (1.4 % p_sup,
0.05 % of the pressure; docs/numerics.md), an accurate result by any measure but p_sup's."""
CHECK_DIVISOR = 4
"""The check run's step is dt_s / CHECK_DIVISOR, its refinement CHECK_DIVISOR times finer. With 2 the
estimate assumes the second order the large steps do not reach (the pressure errors of the paper's
runs at 1 ms are 1.3x their estimate); with 4 the check run is nearly converged, so the estimate
hardly depends on the order (docs/numerics.md#accuracy-guard)."""
BRISTLE_BOUND = 1.05
"""Largest sigma_0 |z| / F_s that passes: the exact solution keeps it <= 1 (from |z(0)| <= F_s / sigma_0)."""
ON_INACCURATE = ("warn", "raise", "ignore")


@dataclass
class AccuracyReport:
    """What the guard found: estimated errors (at their worst sample time), the bristle bound
    ratio, a step that should be adequate, and the parameters' fastest time scales."""

    dt_s: float
    error_x_m: float
    error_p_rel: float
    time_s: float
    bristle_ratio: float
    adequate_dt_s: float
    causes: list[str] = field(default_factory=list)
    note: str = ""

    @property
    def inaccurate(self) -> bool:
        return (
            self.error_x_m > TOL_X_M
            or self.error_p_rel > TOL_P_REL
            or self.bristle_ratio > BRISTLE_BOUND
            or bool(self.note)
        )

    def message(self, where: str = "simulate()") -> str:
        why = [
            f"estimated error {1e3 * self.error_x_m:.3g} mm in x and {100 * self.error_p_rel:.3g} % in p (of p_sup, or of p above it) "
            f"(worst at t = {self.time_s:.4g} s; tolerance {1e3 * TOL_X_M:g} mm / {100 * TOL_P_REL:g} %, "
            f"from this run against one at dt_s / {CHECK_DIVISOR})"
        ]
        if self.bristle_ratio > BRISTLE_BOUND:
            why.append(
                f"the bristle deflection reaches {self.bristle_ratio:.3g} x F_s / sigma_0 (the exact LuGre solution stays below 1)"
            )
        if self.note:
            why.append(self.note)
        causes = (
            "; ".join(self.causes)
            if self.causes
            else "no time scale of the parameters is faster than the paper preset's"
        )
        return (
            f"{where}: AccuracyWarning: dt_s = {self.dt_s:g} s is too large for these parameters: {'; '.join(why)}. "
            f"Fast time scales (h x rate, against the paper preset at the default step): {causes}. "
            f"A step of dt_s <= {self.adequate_dt_s:.3g} s should be adequate."
        )


class AccuracyWarning(RuntimeWarning):
    """The integration step is too large for the parameters (``report``: an :class:`AccuracyReport`)."""

    def __init__(self, message: str, report: AccuracyReport | None = None):
        super().__init__(message)
        self.report = report


class AccuracyError(RuntimeError):
    """``simulate(..., accuracy="raise")``: the step is too large for the parameters (``report``)."""

    def __init__(self, message: str, report: AccuracyReport | None = None):
        super().__init__(message)
        self.report = report


def time_scales(params: ActuatorParams, h: float) -> dict[str, tuple[float, tuple[str, ...]]]:
    """{name: (h x rate, the fields that set it)} for the fast dynamics a fixed step must follow,
    from the parameters alone (chamber stiffness at p_sup in the dead volumes, sliding at 1 m/s)."""
    m = params.moving_mass_kg
    s0, s1 = params.bristle_stiffness_n_per_m, params.bristle_damping_n_s_per_m
    g, p = params.heat_capacity_ratio, params.supply_pressure_pa
    k_air = (
        g * p * (params.area_cap_m2**2 / params.dead_volume_1_m3 + params.area_annulus_m2**2 / params.dead_volume_2_m3)
    )
    mass = ("piston_mass_kg", "load_mass_kg")
    return {
        "h sqrt(sigma_0 / M)": (h * math.sqrt(s0 / m), ("bristle_stiffness_n_per_m", *mass)),
        "h sigma_1 / M": (h * s1 / m, ("bristle_damping_n_s_per_m", *mass)),
        "h sigma_0 (1 m/s) / F_c": (
            h * s0 / params.coulomb_friction_n,
            ("bristle_stiffness_n_per_m", "coulomb_friction_n"),
        ),
        "h sqrt(k_air / M)": (
            h * math.sqrt(k_air / m),
            ("dead_volume_1_m3", "dead_volume_2_m3", "supply_pressure_pa", "bore_diameter_m", *mass),
        ),
        "h sqrt(2 k_s / M_s)": (
            h * math.sqrt(2.0 * params.spool_spring_n_per_m / params.spool_mass_kg),
            ("spool_spring_n_per_m", "spool_mass_kg"),
        ),
        "h c_s / M_s": (
            h * params.spool_damping_n_s_per_m / params.spool_mass_kg,
            ("spool_damping_n_s_per_m", "spool_mass_kg"),
        ),
        "h sqrt(k_c / M)": (h * math.sqrt(params.contact_stiffness_n_per_m / m), ("contact_stiffness_n_per_m", *mass)),
    }


def fast_causes(params: ActuatorParams, h: float, top: int = 3) -> list[str]:
    """The time scales of :func:`time_scales` above twice the paper preset's at the default step,
    fastest relative first, each with the fields that set it and their values."""
    from .integrator import DEFAULT_DT_S

    ref = time_scales(ActuatorParams.paper(), DEFAULT_DT_S)
    out = []
    for name, (val, names) in time_scales(params, h).items():
        r_val = ref[name][0]
        ratio = val / r_val if r_val > 0.0 else (math.inf if val > 0.0 else 0.0)
        if ratio > 2.0:
            fields = ", ".join(f"{n} = {getattr(params, n):g}" for n in names if getattr(params, n) != 0.0)
            out.append((ratio, f"{name} = {val:.3g} ({ratio:.3g}x; {fields})"))
    return [text for _, text in sorted(out, reverse=True)[:top]]


def adequate_step(h: float, error_ratio: float, sample_dt_s: float) -> float:
    """A step that should meet the tolerance: h (1 / error_ratio)^(1/2) for the second-order
    method, halved for the margin, made a whole fraction of ``sample_dt_s``."""
    target = 0.5 * h / math.sqrt(max(error_ratio, 1.0))
    return sample_dt_s / math.ceil(sample_dt_s / target - 1e-9)


def assess(
    params: ActuatorParams,
    h: float,
    sample_dt_s: float,
    t: np.ndarray,
    main: np.ndarray,
    check: np.ndarray,
    check_fault_k: int | None,
    divisor: int = CHECK_DIVISOR,
) -> AccuracyReport:
    """The report of a run: ``main``, ``check`` [n, 4] are x [m], p1, p2 [Pa] and z [m] at the
    samples ``t`` of the returned run and of the check run at h / ``divisor``; ``check_fault_k``:
    the first sample at which the check run had faulted (the comparison stops there), or None."""
    n = len(t) if check_fault_k is None else check_fault_k
    richardson = divisor**2 / (divisor**2 - 1.0)  # err(h) = this |y(h) - y(h / divisor)|, second order
    ex = richardson * np.abs(main[:n, 0] - check[:n, 0])
    scale = np.maximum(params.supply_pressure_pa, np.maximum(np.abs(main[:n, 1:3]), np.abs(check[:n, 1:3])))
    ep = richardson * np.max(np.abs(main[:n, 1:3] - check[:n, 1:3]) / scale, axis=1)
    ratio = np.maximum(ex / TOL_X_M, ep / TOL_P_REL)
    k = int(np.argmax(ratio)) if n else 0
    z_ratio = float(np.max(np.abs(main[:, 3]))) * params.bristle_stiffness_n_per_m / params.static_friction_n
    worst = float(ratio[k]) if n else 0.0
    note = ""
    if check_fault_k is not None:
        note = f"the check run at dt_s / {divisor} faulted at t = {t[check_fault_k]:.4g} s, where this one did not"
    report = AccuracyReport(
        dt_s=h,
        error_x_m=float(ex[k]) if n else 0.0,
        error_p_rel=float(ep[k]) if n else 0.0,
        time_s=float(t[k]) if n else 0.0,
        bristle_ratio=z_ratio,
        adequate_dt_s=0.0,
    )
    if report.inaccurate or note:
        report.note = note
        # off the bristle bound or with a faulted check run the estimate says little: a quarter
        # step at least; an error of 1000x the tolerance is past the asymptotic range of the
        # h^2 scaling, so the suggestion stops at h / 64
        worst = max(worst, 4.0 if z_ratio > BRISTLE_BOUND or note else 0.0)
        worst = min(worst, 1024.0)
        report.adequate_dt_s = adequate_step(h, worst, sample_dt_s)
        report.causes = fast_causes(params, h)
    return report


def bristle_ratio(states: np.ndarray, prms: np.ndarray) -> np.ndarray:
    """sigma_0 |z| / F_s of state rows [..., NS] with packed parameters [..., NP]: above
    ``BRISTLE_BOUND`` the integration has left the LuGre solution (a step too large for the
    bristles). Cheap enough to run on every env step."""
    return np.abs(states[..., L.Z]) * prms[..., L.K_SIGMA0] / prms[..., L.K_FS]
