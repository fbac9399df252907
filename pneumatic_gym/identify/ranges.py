"""Domain-randomization ranges from a fit's uncertainty: the ``randomization.json`` of a fit.

The env draws every episode around its nominal plant (:class:`~pneumatic_gym.envs.randomization.
RandomizationRanges`). With the fitted set as the nominal, the range of a fitted field that the
env randomizes comes from the fit's 1-sigma ``s`` of the fitted value ``v``:

* scale fields (friction, leaks, discharge coefficients, dead volumes, tube length):
  ``*U(1 - h, 1 + h)``, ``h = max(k s / v, floor)``; with ISO 6358 valves a fitted sonic
  conductance C sets the range of its path's c_d factor, which the env applies to C;
* the load mass (drawn as a value, ``=U(a, b)``): ``v - h .. v + h``, ``h = max(k s, floor v)``;
* offset fields (supply pressure, inclination; measured, not fitted by default):
  ``+U(-h, h)``, ``h = max(k s, the default range's half-width)``;

each then clipped so that every draw stays inside the fit's search box (inside the parameter
table's valid range). The floor (default 30 %) is there because the sigma covers measurement
noise only, not model error: on the validation's hidden plant the tube length came back 34 %
long with a sigma of 0.4 % (an unmodelled 1 ms sensor delay; the true value is 0.75 x the
fitted one), and seal friction drifts by tens of percent with temperature, wear and
lubrication. A field the logs do not constrain has a huge sigma: its range is the search box.
Fields not fitted, and fitted fields the env does not randomize (e.g. the spool damping,
used as fitted in every episode), keep the default ranges.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, replace

from ..envs.randomization import OFFSET, RANDOMIZED_FIELDS, SCALE, SET, RandomizationRanges
from ..envs.randomization import load_ranges as load
from ..envs.randomization import save_ranges as save
from ..params import ISO_CONDUCTANCE_OF, ActuatorParams
from .fit import FieldResult

K_SIGMA = 2.0
"""Default half-width of a range in fit sigmas."""
FLOOR = 0.3
"""Default smallest half-width, relative to the fitted value (scale fields and the load mass)."""
K_RANGE = (0.0, 10.0)
"""Valid (exclusive lo, inclusive hi) of ``k``."""
FLOOR_RANGE = (0.0, 1.0)
"""Valid [lo, hi) of ``floor``."""
__all__ = ["FLOOR", "K_SIGMA", "RangeRow", "check_settings", "load", "markdown", "ranges_from_fit", "save"]


@dataclass(frozen=True)
class RangeRow:
    """How one fitted field's range was derived (report.md and fit.json)."""

    name: str
    rule: str  # "scale", "set", "offset", or "not randomized by the env"
    value: float  # fitted [SI]
    std: float  # 1-sigma [SI]
    range: tuple[float, float] | None  # the RandomizationRanges entry (factor, value or offset); None: not randomized
    bound: str  # what set the width: "k sigma", "floor", "default range", "search box", or ""


def check_settings(k: float, floor: float, names: tuple[str, str] = ("randomization k", "randomization floor")) -> None:
    """ValueError naming the setting (``names``: how the caller spells k and floor) and its valid range."""
    if isinstance(k, bool) or not isinstance(k, (int, float)) or not (K_RANGE[0] < k <= K_RANGE[1]):
        raise ValueError(f"{names[0]} = {k!r} sigmas: valid ({K_RANGE[0]:g}, {K_RANGE[1]:g}]")
    if isinstance(floor, bool) or not isinstance(floor, (int, float)) or not (FLOOR_RANGE[0] <= floor < FLOOR_RANGE[1]):
        raise ValueError(
            f"{names[1]} = {floor!r} (relative half-width): valid [{FLOOR_RANGE[0]:g}, {FLOOR_RANGE[1]:g})"
        )


def _row(f: FieldResult, k: float, floor: float, default: tuple) -> RangeRow:
    v, s = f.value, f.std if math.isfinite(f.std) else math.inf
    if f.name in SCALE:  # factors of v
        if v <= 0:
            return RangeRow(f.name, "scale", v, s, (1.0, 1.0), "fitted value 0: a factor cannot widen it")
        ref, sig, fl, what = 1.0, k * s / v, floor, "floor"
        lo, hi = f.lo / v, f.hi / v
    elif f.name in SET:  # values
        ref, sig, fl, what = v, k * s, floor * abs(v), "floor"
        lo, hi = f.lo, f.hi
    else:  # offsets from v
        ref, sig, fl, what = 0.0, k * s, 0.5 * (default[1] - default[0]), "default range"
        lo, hi = f.lo - v, f.hi - v
    h = max(sig, fl)
    bound = "k sigma" if sig >= fl else what
    a, b = max(ref - h, lo), min(ref + h, hi)
    if a > ref - h or b < ref + h:
        bound = "search box" if bound == "k sigma" else f"{bound}, clipped at the search box"
    rule = "scale" if f.name in SCALE else "set" if f.name in SET else "offset"
    return RangeRow(f.name, rule, v, s, (float(min(a, b)), float(max(a, b))), bound)


def ranges_from_fit(
    fitted: Sequence[FieldResult],
    k: float = K_SIGMA,
    floor: float = FLOOR,
    defaults: RandomizationRanges | None = None,
    params: ActuatorParams | None = None,
) -> tuple[RandomizationRanges, list[RangeRow]]:
    """(ranges around the fitted set, one :class:`RangeRow` per fitted field); see the module doc.

    ``params``: the fitted set as saved (``FitResult.params``); its values are the nominal the
    ranges scale (they differ from a field's search coordinate where the fit projects it, e.g.
    F_s raised to F_c)."""
    check_settings(k, floor)
    defaults = RandomizationRanges() if defaults is None else defaults
    rows, changes = [], {}
    cd_of = {c: cd for cd, c in ISO_CONDUCTANCE_OF.items()}
    iso = params is None or params.valve_flow_model == 1.0
    for f in fitted:
        if params is not None:
            f = replace(f, value=float(getattr(params, f.name)))
        if iso and f.name in cd_of:  # the env scales an ISO valve's C by the c_d factor
            cd = cd_of[f.name]
            row = _row(replace(f, name=cd), k, floor, getattr(defaults, cd))
            assert row.range is not None
            changes[cd] = row.range
            row = replace(row, name=f.name, bound=f"{row.bound}; as the range of {cd}, which scales C")
        elif f.name in SCALE or f.name in SET or f.name in OFFSET:
            row = _row(f, k, floor, getattr(defaults, f.name))
            assert row.range is not None
            changes[f.name] = row.range
        else:
            why = "contact field (force task): default range" if f.name in RANDOMIZED_FIELDS else ""
            row = RangeRow(f.name, why or "not randomized by the env", f.value, f.std, None, "")
        rows.append(row)
    return RandomizationRanges(**{**asdict(defaults), **changes}), rows


def markdown(rows: Sequence[RangeRow], k: float, floor: float) -> list[str]:
    """The report.md section on randomization.json."""
    lines = [
        "## Randomization for training (randomization.json)",
        "",
        "`randomization.json` holds domain-randomization ranges around this fit for "
        "`python train.py --nominal-params params.json --randomization randomization.json` (or "
        '`gym.make(..., nominal_params=..., ranges=json.load(open("randomization.json")))`). A fitted '
        f"field's range is {k:g} sigma either side of the fitted value, but never narrower than ±{100 * floor:.0f} % "
        "of it (the sigma covers measurement noise, not model error: the validation's tube length came "
        "back 34 % long with a 0.4 % sigma), and clipped to the search box; a field the logs do not "
        "constrain gets its whole search box. Fields not fitted keep the env's default ranges.",
        "",
        "| field | rule | fitted | 1-sigma | range | set by |",
        "|---|---|---|---|---|---|",
    ]
    for r in rows:
        rng = "-" if r.range is None else f"[{r.range[0]:.4g}, {r.range[1]:.4g}]"
        rule = {"scale": "fitted × U(a, b)", "set": "U(a, b)", "offset": "fitted + U(a, b)"}.get(r.rule, r.rule)
        lines.append(f"| `{r.name}` | {rule} | {r.value:.4g} | {r.std:.2g} | {rng} | {r.bound or '-'} |")
    return lines + [""]
