"""The rig-physics suite: suite v1's references on plants with the rig physics switched on.

``python evaluate.py --suite rig``. The references are suite v1's, value for value
(:func:`~pneumatic_gym.benchmark.suite.suite_references`, drawn from ``SUITE_SEED``); the plants
are built from :meth:`ActuatorParams.rig <pneumatic_gym.params.ActuatorParams.rig>` and
:meth:`RandomizationRanges.rig <pneumatic_gym.envs.randomization.RandomizationRanges.rig>`
(docs/results.md#rig-suite cites every value), seeded from ``RIG_SUITE_SEED``:

| plant   | what                                                                                |
|---------|-------------------------------------------------------------------------------------|
| nominal | the rig preset, no noise, the rig's nominal sensors (``RIG_SENSORS["nominal"]``: 1 sample latency, 5 um encoder, 1 ms pressure lag) |
| hard    | the hard corner of the rig box (v1's rule, plus the narrow tube, low ISO 6358 ``b``, longest coil lag, widest hysteresis, largest offset), max noise, 2 samples latency, coarsest encoder, slowest pressure sensor |
| light   | the opposite corner, no noise, the finest and fastest sensors of the box            |
| rand-k  | ``N_RANDOM_PLANTS`` draws of the rig randomizer (rig physics included); noise, latency and sensor models drawn by the env from the rig ranges at the plant's reset seed |

Every plant's env gets ``nominal_params`` = the rig preset and its own ``ranges`` (the rig
profile with the sensors pinned where the table says so); the episode parameters are pinned
through the reset option ``params``. Every plant is LuGre-passive (no ``PassivityWarning``).

The agents keep the models and gains they were designed with (the paper preset; the rig
preset for the rig-trained baselines ``pid_rig`` and ``cascade_rig``): the ratio of an agent's
rig score to its suite-v1 score (:func:`sim_to_real`) is the benchmark's sim-to-real gap.

**Rig suite v2** (``python evaluate.py --suite rig2``) is rig suite v1 with compliant end stops:
the ``rig2`` preset (:meth:`ActuatorParams.rig2 <pneumatic_gym.params.ActuatorParams.rig2>`, a
polyurethane bumper) and the ``rig2`` profile (:meth:`RandomizationRanges.rig2
<pneumatic_gym.envs.randomization.RandomizationRanges.rig2>`, the stops drawn last). It keeps v1's
plant seed, so each of its plants is rig v1's plant with a bumper added (the hard corner's the
stiffest, least damped one): rig v2 / rig v1 is the stops' own effect. Rig v1 stays as published.
A published suite never changes: a change here is a new entry of :data:`RIG_SUITES`.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from pneumatic_gym import ActuatorParams
from pneumatic_gym.envs import task_of
from pneumatic_gym.envs.randomization import (
    RANDOMIZED_FIELDS,
    RANGE_PROFILES,
    RIG_FIELDS,
    STOP_FIELDS,
    RandomizationRanges,
    randomize_params,
    ranges_to_dict,
    stop_draws,
)
from pneumatic_gym.envs.task import make_spec

from .suite import _HARD_LOW, N_PER_KIND, N_RANDOM_PLANTS, Scenario, cross, suite_references

RIG_SUITE_VERSION = 1
RIG_SUITE_SEED = 7_772_001  # held out, and apart from SUITE_SEED: the plants only (the references are v1's)


@dataclass(frozen=True)
class RigSuite:
    """One published rig suite: its ``--suite`` name, version, preset, randomization profile and plant seed."""

    name: str
    version: int
    preset: str
    """the nominal plant (``ActuatorParams.preset``)"""
    profile: str
    """the randomization profile (``RANGE_PROFILES``)"""
    seed: int
    description: str


RIG_SUITES = {
    "rig": RigSuite("rig", RIG_SUITE_VERSION, "rig", "rig", RIG_SUITE_SEED, "the rig preset"),
    "rig2": RigSuite("rig2", 2, "rig2", "rig2", RIG_SUITE_SEED, "the rig v2 preset (rig physics and compliant stops)"),
}
"""The rig suites by ``--suite`` name; rig v2 keeps v1's plant seed (module docstring)."""

_RIG_HARD_LOW = (
    "tube_diameter_m",
    "inlet_critical_pressure_ratio",
    "exhaust_critical_pressure_ratio",
    "stop_damping_ratio",
)
"""Rig fields whose low end is the harder plant (a narrower tube, a lower b: less flow; a less
damped bumper: more rebound)."""

_NOISE = ("position_noise_m", "velocity_noise_m_per_s", "pressure_noise_pa", "force_noise_n")
RIG_SENSORS: dict[str, dict[str, float] | None] = {
    "nominal": {"noise": 0.0, "latency_steps": 1, "position_resolution_m": 5e-6, "pressure_lag_s": 1e-3},
    "hard": {"noise": 1.0, "latency_steps": 2, "position_resolution_m": 1e-5, "pressure_lag_s": 2e-3},
    "light": {"noise": 0.0, "latency_steps": 1, "position_resolution_m": 1e-6, "pressure_lag_s": 0.5e-3},
    "rand": None,
}
"""The sensors of each rig plant: ``noise`` as a share of the top of each noise range, the latency
[control steps], the encoder quantum [m] and the pressure-sensor lag [s]; ``None``: drawn by the env."""


class _SequenceRng:
    """Stands in for the rng of ``randomize_params``: answers its uniform calls in turn with the
    given vectors (the corner's 0s and 1s), so the env's own rules build the corner."""

    def __init__(self, *vectors):
        self.vectors = [np.asarray(v, dtype=float) for v in vectors]

    def uniform(self, size=None):
        return self.vectors.pop(0).copy()


def rig_corner_params(nominal: ActuatorParams, ranges: RandomizationRanges, hard: bool, contact: bool) -> dict:
    """Parameters at one corner of a box that may draw the rig physics (v1's rule for the v1 fields)."""
    u = [float((name in _HARD_LOW) != hard) for name in RANDOMIZED_FIELDS]
    active = [n for n in RIG_FIELDS if getattr(ranges, n)[1] > getattr(ranges, n)[0]]
    u_rig = [float((name in _RIG_HARD_LOW) != hard) for name in active]
    p = randomize_params(nominal, _SequenceRng(u, u_rig), ranges, contact=contact)  # type: ignore[arg-type]  # duck-typed rng
    u_stop = [
        float((name in _RIG_HARD_LOW) != hard)
        for name in STOP_FIELDS
        if getattr(ranges, name)[1] > getattr(ranges, name)[0]
    ]
    stops = stop_draws(nominal, _SequenceRng(u_stop), ranges, p.piston_mass_kg + p.load_mass_kg)  # type: ignore[arg-type]
    return p.replace(**stops).to_dict()


def pinned_sensors(ranges: RandomizationRanges, plant: str) -> RandomizationRanges:
    """``ranges`` with the sensors of ``RIG_SENSORS[plant]`` pinned (degenerate ranges: the env's
    draws give exactly these values); the parameter ranges are kept (the params are pinned by reset)."""
    sen = RIG_SENSORS[plant]
    if sen is None:
        return ranges
    ch: dict[str, tuple] = {n: (sen["noise"] * getattr(ranges, n)[1],) * 2 for n in _NOISE}
    ch["latency_steps"] = (int(sen["latency_steps"]),) * 2
    for n in ("position_resolution_m", "pressure_lag_s"):
        ch[n] = (sen[n], sen[n])
    return dataclasses.replace(ranges, **ch)


def build_rig_suite(
    env_id: str, n_per_kind: int = N_PER_KIND, n_random_plants: int = N_RANDOM_PLANTS, suite: str = "rig"
) -> list[Scenario]:
    """The scenarios of rig suite ``suite`` (a key of :data:`RIG_SUITES`) for ``env_id``
    (deterministic): suite v1's references, in v1's order, on the rig plants nominal, hard,
    light, rand-0..."""
    d = RIG_SUITES[suite]
    force = task_of(env_id) == "force"
    task = "force" if force else "position"
    rig = ActuatorParams.preset(d.preset)
    spec = make_spec(task=task, randomize=True, nominal_params=rig, ranges=RANGE_PROFILES[d.profile]())
    nom, ranges = spec.nominal, spec.ranges
    refs = suite_references(spec, n_per_kind)  # v1's values: the rig keeps the paper's stroke

    def kw(plant: str) -> dict:
        return {
            "randomize": True,
            "nominal_params": rig.to_dict(),
            "ranges": ranges_to_dict(pinned_sensors(ranges, plant)),
        }

    seed = d.seed
    plants: list[tuple[str, dict, dict | None, int]] = [("nominal", kw("nominal"), nom.to_dict(), seed)]
    plants.append(("hard", kw("hard"), rig_corner_params(nom, ranges, True, force), seed + 100))
    plants.append(("light", kw("light"), rig_corner_params(nom, ranges, False, force), seed + 1))
    # the stops come from their own stream, so the other draws stay rig v1's plant by plant
    prng, srng = np.random.default_rng(seed + 2), np.random.default_rng(seed + 3)
    for k in range(n_random_plants):
        p = randomize_params(nom, prng, ranges, contact=force)
        p = p.replace(**stop_draws(nom, srng, ranges, p.piston_mass_kg + p.load_mass_kg))
        plants.append((f"rand-{k}", kw("rand"), p.to_dict(), seed + 10 + k))
    return cross(refs, plants)


GAP_COLS = ("rmse", "itae")
"""The metrics of the sim-to-real table."""


def sim_to_real(rig_rows: dict[str, list[dict]], v1_rows: dict[str, list[dict]]) -> dict[str, dict]:
    """Per agent: its mean RMSE and ITAE on the rig suite and on suite v1, their ratio rig / v1
    (``<metric>_ratio``; > 1: worse on the rig), the geometric mean over the paired scenarios
    (same reference, same plant slot) of the per-scenario ratio (``<metric>_paired``), and the
    faults of each suite. The two lists must pair scenario by scenario (same sizes); an agent
    with rows on one suite only (the oracle where one suite has no stored frontier) is left out."""
    from .scoring import gmean_ratio, means

    out = {}
    for name, rows in rig_rows.items():
        if name not in v1_rows:
            continue
        ref = v1_rows[name]
        if [r["scenario"] for r in rows] != [r["scenario"] for r in ref]:
            raise ValueError(f"{name}: the rig and v1 scenario lists do not pair")
        m_rig, m_v1, paired = means(rows, GAP_COLS), means(ref, GAP_COLS), gmean_ratio(rows, ref, GAP_COLS)
        row: dict[str, float | int] = {
            "faults_rig": sum(r["fault"] for r in rows),
            "faults_v1": sum(r["fault"] for r in ref),
        }
        for k in GAP_COLS:
            ratio = m_rig[k] / m_v1[k] if m_v1[k] > 0 else math.nan
            row.update({f"{k}_rig": m_rig[k], f"{k}_v1": m_v1[k], f"{k}_ratio": ratio, f"{k}_paired": paired[k]})
        out[name] = row
    return out


def sim_to_real_table(gap: dict[str, dict], task: str, version: int = RIG_SUITE_VERSION) -> str:
    """The Markdown sim-to-real table of :func:`sim_to_real` (rig suite ``version`` against v1)."""
    from .report import fmt, fmt_ratio

    head = ["agent", "RMSE v1", "RMSE rig", "RMSE rig/v1", "ITAE v1", "ITAE rig", "ITAE rig/v1", "faults v1/rig"]
    lines = [
        f"### Sim-to-real gap (rig suite v{version} / suite v1: ratio of the means; "
        "paired = geometric mean of the per-scenario ratios)",
        "",
        "| " + " | ".join(head) + " |",
        "|" + "---|" * len(head),
    ]
    for name, g in gap.items():
        cells = [name]
        for k in GAP_COLS:
            ratio = f"{fmt_ratio(g[f'{k}_ratio'])} (paired {fmt_ratio(g[f'{k}_paired'])})"
            cells += [fmt(g[f"{k}_v1"], k, task), fmt(g[f"{k}_rig"], k, task), ratio]
        cells.append(f"{g['faults_v1']}/{g['faults_rig']}")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)
