"""The paper's reported figures: targets with tolerances, and their values on simulations (a)-(l).

``evaluate(trajs, half_stroke_m)`` turns the twelve trajectories into one row per figure
with the simulated value, the target, the accepted band [lo, hi] and a normalized
distance (0 inside the band's centre, 1 at its edge) that the calibration minimizes.
Tolerances: the paper's own words where it gives them ("about 20 ms": 15-25 ms; "almost
6 MPa": +-15 %; "around 2.3": +-20 %), +-5 % on the four speeds it quotes to 2-3 digits,
and +-10 ms on "around 30 ms" / "near 40 ms".
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import pneumatic_gym as pg

from . import features as m

PULSE_20N_S = 0.1  # paper, table "Elasticity simulations": t_a of the 20 N runs
DROP_MIN_FRACTION = 0.2  # "abrupt": at least a fifth of the speed lost within 5 ms
SUPPLY_PA = 701325.0  # paper: supply and ambient pressure (absolute)
AMBIENT_PA = 101325.0
ONSET_KPA = 1.0  # a driving-chamber pressure rise of 1 kPa marks the pressure onset


@dataclass(frozen=True)
class Figure:
    key: str
    what: str
    unit: str  # SI unit of simulated/target/lo/hi
    target: float
    lo: float
    hi: float
    weight: float  # weight in the calibration objective
    scale: float  # one-sided bands: the shortfall that counts as distance 1

    def distance(self, value: float) -> float:
        """Two-sided band: |value - target| / half-width (1 at the edge). One-sided
        (lo or hi infinite, or lo == hi): shortfall beyond the bound / scale."""
        if not math.isfinite(value):
            return 10.0
        if math.isfinite(self.lo) and math.isfinite(self.hi) and self.hi > self.lo:
            return abs(value - self.target) / (0.5 * (self.hi - self.lo))
        short = max(self.lo - value, value - self.hi, 0.0)
        return short / self.scale


def _band(key, what, unit, target, rel=None, abs_=None, weight=1.0, lo=None, hi=None, scale=1.0):
    if rel is not None:
        lo, hi = sorted((target * (1 - rel), target * (1 + rel)))
    elif abs_ is not None:
        lo, hi = target - abs_, target + abs_
    return Figure(key, what, unit, target, lo, hi, weight, scale)


FIGURES: tuple[Figure, ...] = (
    _band("speed_a", "(a) peak speed, extending, no load", "m/s", 2.56, rel=0.05),
    _band("speed_b", "(b) peak speed, extending, 5 kg", "m/s", 1.5, rel=0.05),
    _band("speed_c", "(c) peak speed, retracting, no load", "m/s", -2.41, rel=0.05),
    _band("speed_d", "(d) peak speed, retracting, 5 kg", "m/s", -1.35, rel=0.05),
    *(
        _band(f"dead_{k}", f"({k}) dead time before |x - x0| > 0.1 mm", "s", 0.020, abs_=0.005, weight=0.5)
        for k in "abcd"
    ),
    *(
        _band(
            f"onset_{k}",
            f"({k}) driving-chamber pressure +1 kPa (paper: rises from t = 0)",
            "s",
            0.0,
            lo=-math.inf,
            hi=0.005,
            weight=0.25,
            scale=0.005,
        )
        for k in "abcd"
    ),
    *(
        _band(
            f"drop_frac_{k}",
            f"({k}) largest speed loss within 5 ms while moving",
            "-",
            DROP_MIN_FRACTION,
            lo=DROP_MIN_FRACTION,
            hi=math.inf,
            weight=0.5,
            scale=0.1,
        )
        for k in "ac"
    ),
    *(
        _band(
            f"drop_time_{k}", f"({k}) time of that speed loss (paper: near 40 ms)", "s", 0.040, abs_=0.010, weight=0.5
        )
        for k in "ac"
    ),
    *(_band(f"stop_{k}", f"({k}) rod stops moving (|v| <= 1 cm/s until 0.1 s)", "s", 0.030, abs_=0.010) for k in "ef"),
    *(
        _band(
            f"osc_{k}",
            f"({k}) velocity reversals while the 20 N act (paper: none)",
            "-",
            0.0,
            lo=0.0,
            hi=0.0,
            weight=0.5,
        )
        for k in "ef"
    ),
    _band(
        "bounds",
        "(a)-(d) worst pressure excursion beyond p_sup (driving) or below p_atm (exhaust)",
        "-",
        0.0,
        lo=-math.inf,
        hi=0.02,
        weight=2.0,
        scale=0.02,
    ),
    _band("p2_peak_h", "(h) chamber-2 peak, 250 N hit compressing chamber 2", "Pa", 6e6, rel=0.15),
    _band("amp_ratio", "amplitude (e)-(h) / (i)-(l), geometric mean of 4 pairs", "-", 2.3, rel=0.20),
    _band(
        "final_min",
        "smallest |x_end - x0| of (e)-(h) (paper: not back at 0)",
        "m",
        1e-4,
        lo=1e-4,
        hi=math.inf,
        weight=0.5,
        scale=1e-4,
    ),
    _band(
        "final_ratio",
        "largest |x_end - x0| ratio pressurized / 1 atm (paper: closer to 0)",
        "-",
        1.0,
        lo=-math.inf,
        hi=1.0,
        weight=0.5,
        scale=1.0,
    ),
    _band("hit_rev", "velocity reversals (g)+(h) (paper: hits oscillate)", "-", 1.0, lo=1.0, hi=math.inf, weight=0.25),
    _band(
        "hit_rev_more",
        "reversals (k)+(l) minus (g)+(h) (paper: pressurized more oscillatory)",
        "-",
        0.0,
        lo=0.0,
        hi=math.inf,
        weight=0.25,
    ),
)
BY_KEY = {f.key: f for f in FIGURES}
PAIRS = (("e", "i"), ("f", "j"), ("g", "k"), ("h", "l"))


def run_paper(params: pg.ActuatorParams, on_fault: str = "warn") -> dict[str, pg.Trajectory]:
    """Simulate (a)-(l) with ``params`` (the load of (b), (d) is set by the scenarios);
    ``on_fault`` as in :func:`pneumatic_gym.simulate` (the calibration scores faults: "ignore")."""
    return {k: pg.simulate(**kw, on_fault=on_fault) for k, kw in pg.paper_scenarios(params).items()}


def values(trajs: dict[str, pg.Trajectory], half_stroke_m: float) -> dict[str, float]:
    """Simulated value of every figure, plus informative extras (per-pair amplitude ratios)."""
    out: dict[str, float] = {}
    drive = {"a": "p1", "b": "p1", "c": "p2", "d": "p2"}
    for k in "abcd":
        tr = trajs[k]
        out[f"speed_{k}"] = m.peak_speed(tr.v)
        out[f"dead_{k}"] = m.dead_time(tr.t, tr.x)
        p = getattr(tr, drive[k])
        out[f"onset_{k}"] = m.dead_time(tr.t, p, threshold_m=ONSET_KPA * 1e3)  # same "first exceed" rule
    # Physically an expanding chamber fed from the supply cannot exceed p_sup, nor can a
    # chamber venting to ambient fall below p_atm; the delayed pipe flow (valve flow computed
    # from today's chamber pressure, delivered L_t/c later) can break both in a delayed-
    # feedback limit cycle, and such sets must not be chosen for what the artifact does.
    exc = []
    for k in "abcd":
        tr, exh = trajs[k], {"p1": "p2", "p2": "p1"}[drive[k]]
        p_sup, p_atm = SUPPLY_PA, AMBIENT_PA
        exc.append(max(getattr(tr, drive[k]).max() / p_sup - 1.0, 1.0 - getattr(tr, exh).min() / p_atm))
    out["bounds"] = max(exc)
    for k in "ac":
        tr = trajs[k]
        out[f"drop_frac_{k}"], out[f"drop_time_{k}"] = m.speed_drop(tr.t, tr.x, tr.v, half_stroke_m)
    for k in "ef":
        tr = trajs[k]
        out[f"stop_{k}"] = m.stop_time(tr.t, tr.v, PULSE_20N_S)
        out[f"osc_{k}"] = m.reversals(tr.t, tr.v, PULSE_20N_S)
    out["p2_peak_h"] = m.peak(trajs["h"].p2)
    logs = []
    for a, b in PAIRS:
        r = m.amplitude(trajs[a].x) / max(m.amplitude(trajs[b].x), 1e-12)
        out[f"amp_ratio_{a}{b}"] = r
        logs.append(math.log(r))
    out["amp_ratio"] = math.exp(sum(logs) / len(logs))
    out["final_min"] = min(abs(m.final_offset(trajs[k].x)) for k in "efgh")
    out["final_ratio"] = max(
        abs(m.final_offset(trajs[b].x)) / max(abs(m.final_offset(trajs[a].x)), 1e-12) for a, b in PAIRS
    )
    rev = {k: m.reversals(trajs[k].t, trajs[k].v) for k in "ghkl"}
    out["hit_rev"] = rev["g"] + rev["h"]
    out["hit_rev_more"] = rev["k"] + rev["l"] - rev["g"] - rev["h"]
    out["p2_peak_l"] = m.peak(trajs["l"].p2)
    out["faults"] = sum(tr.fault != 0 for tr in trajs.values())
    return out


def evaluate(trajs: dict[str, pg.Trajectory], half_stroke_m: float) -> list[dict]:
    """One row per figure: key, what, unit, simulated, target, lo, hi, passed, distance, weight."""
    vals = values(trajs, half_stroke_m)
    rows = []
    for f in FIGURES:
        v = float(vals[f.key])
        ok = math.isfinite(v) and f.lo <= v <= f.hi
        rows.append({**asdict(f), "simulated": v, "passed": bool(ok), "distance": f.distance(v)})
    return rows


def objective(rows: list[dict]) -> float:
    """Weighted sum of squared normalized distances (the calibration's scalar)."""
    return float(sum(r["weight"] * min(r["distance"], 10.0) ** 2 for r in rows))
