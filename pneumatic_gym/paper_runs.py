"""The paper's simulations (a)-(l) as keyword arguments of :func:`pneumatic_gym.simulate`.

Paper tables "High speed simulations" and "Elasticity simulations". The paper does not
give the start position of (a)-(d): we start each run at the stop it moves away from
(x0 = -L_r/2 for the extending runs (a)-(b), +L_r/2 for (c)-(d)), so the whole stroke is
available, which the loaded runs need (docs/model.md#parameter-ranges). Sign convention: a positive
F_ext opposes positive motion, so F_ext < 0 pushes the rod out and compresses chamber 2.
"""

from __future__ import annotations

from .params import ActuatorParams

HIGH_SPEED_DURATION_S = 0.30
ELASTIC_DURATION_S = 0.30
PRESSURIZED_P2_PA = 815707.0  # paper, table "Elasticity simulations"


def paper_scenarios(params: ActuatorParams | None = None) -> dict[str, dict]:
    """``{"a": kwargs, ..., "l": kwargs}`` with ``simulate(**kwargs)`` running that simulation."""
    p = ActuatorParams.paper() if params is None else params
    half = 0.5 * p.stroke_m
    out: dict[str, dict] = {}
    for key, (i1, i2, load, x0) in {
        "a": (0.5, -0.5, 0.0, -half),
        "b": (0.5, -0.5, 5.0, -half),
        "c": (-0.5, 0.5, 0.0, half),
        "d": (-0.5, 0.5, 5.0, half),
    }.items():
        out[key] = dict(
            params=p.replace(load_mass_kg=load), duration_s=HIGH_SPEED_DURATION_S, currents_a=(i1, i2), x0_m=x0
        )
    elastic = {"e": (20.0, 0.1), "f": (-20.0, 0.1), "g": (250.0, 0.01), "h": (-250.0, 0.01)}
    for pressurized, keys in ((False, "efgh"), (True, "ijkl")):
        for key, (force, t_a) in zip(keys, elastic.values()):
            out[key] = dict(
                params=p,
                duration_s=ELASTIC_DURATION_S,
                currents_a=(0.0, 0.0),
                f_ext_n=_pulse(force, t_a),
                x0_m=0.0,
                p1_0_pa=p.supply_pressure_pa if pressurized else p.ambient_pressure_pa,
                p2_0_pa=PRESSURIZED_P2_PA if pressurized else p.ambient_pressure_pa,
            )
    return out


class _pulse:
    """F(t) = force_n for 0 <= t < duration_s, else 0 (picklable, unlike a lambda)."""

    def __init__(self, force_n: float, duration_s: float):
        self.force_n = force_n
        self.duration_s = duration_s

    def __call__(self, t: float) -> float:
        return self.force_n if t < self.duration_s - 1e-12 else 0.0

    def __repr__(self) -> str:
        return f"pulse({self.force_n:g} N for {self.duration_s:g} s)"
