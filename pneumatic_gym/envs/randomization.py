"""Domain randomization: pure functions of (nominal parameters, rng) -> episode parameters.

Every range in :class:`RandomizationRanges` is commented with how it is applied (MuJoCo
Playground convention): set ``=U(a,b)`` (the value is drawn), scale ``*U(a,b)`` (nominal
times a draw) or offset ``+U(a,b)`` (nominal plus a draw). Draws come only from the rng
passed in (the env's ``np_random``), in a fixed order, so seeding is exact; a range with
a == b still consumes its draw, so pinning one range never shifts the others. The
exception are the sensor models (``SENSOR_MODEL_FIELDS``), drawn last and only when a < b,
and the rig physics (``RIG_FIELDS``: tube bore, ISO 6358 critical ratios, coil lag, solenoid
hysteresis, spool offset), drawn after the other parameters and only when a < b, so that their
defaults leave the stream of earlier versions unchanged; the compliant end stops
(``STOP_FIELDS``) are an episode's very last draw, by the same rule. :meth:`RandomizationRanges.rig` is the
profile around the ``rig`` preset (docs/results.md#rig-suite cites each range),
:meth:`RandomizationRanges.rig2` the rig v2 profile around the ``rig2`` preset.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass, fields
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from ..atomic import atomic_write_text
from ..params import ISO_CONDUCTANCE_OF, PARAMETER_TABLE, STOP_STIFFNESS_MIN_N_PER_M, ActuatorParams

SENSOR_MODEL_FIELDS = ("position_resolution_m", "pressure_lag_s")
"""Sensor-model ranges drawn after the latency, each only when its range is non-degenerate."""
RIG_SCALE = (
    "tube_diameter_m",
    "inlet_critical_pressure_ratio",
    "exhaust_critical_pressure_ratio",
    "coil_time_constant_s",
    "solenoid_hysteresis_a",
)
RIG_OFFSET = ("spool_offset_m",)
RIG_FIELDS = RIG_SCALE + RIG_OFFSET
"""Rig-physics ranges (ActuatorParams fields), drawn after ``RANDOMIZED_FIELDS`` in this order,
only those with a < b; a degenerate range leaves the nominal value (no draw)."""
STOP_SCALE = ("stop_stiffness_n_per_m",)
STOP_FIELDS = (*STOP_SCALE, "stop_damping_ratio")
"""Compliant end-stop ranges (rig v2), drawn by :func:`stop_draws` as an episode's last draw, in
this order, only those with a < b: the stiffness as a factor on the nominal k_hs, the damping as the ratio
zeta = c_hs / (2 sqrt(k_hs M)) of the episode's moving mass M (piston plus drawn load), so that
a heavier load keeps the bumper's restitution (docs/parameters.md#end-stops)."""


@dataclass(frozen=True)
class RandomizationRanges:
    """Per-episode randomization ranges, SI units. ``(a, b)`` pairs, a <= b."""

    # LuGre friction (all six parameters)
    bristle_stiffness_n_per_m: tuple = (0.5, 2.0)  # *U(a,b)
    bristle_damping_n_s_per_m: tuple = (0.5, 2.0)  # *U(a,b)
    viscous_friction_n_s_per_m: tuple = (0.7, 1.3)  # *U(a,b)
    coulomb_friction_n: tuple = (0.7, 1.3)  # *U(a,b)
    static_friction_n: tuple = (0.7, 1.3)  # *U(a,b), then raised to >= F_c
    stribeck_velocity_m_per_s: tuple = (0.5, 2.0)  # *U(a,b)
    # leakage (both seals)
    piston_seal_leak_area_m2: tuple = (0.0, 3.0)  # *U(a,b)
    rod_seal_leak_area_m2: tuple = (0.0, 3.0)  # *U(a,b)
    # load and mounting
    load_mass_kg: tuple = (0.0, 1.0)  # =U(a,b)
    inclination_rad: tuple = (-0.2, 0.2)  # +U(a,b)
    # supply and valves
    supply_pressure_pa: tuple = (-1.0e5, 1.0e5)  # +U(a,b)
    inlet_discharge_coeff: tuple = (0.8, 1.2)  # *U(a,b)
    exhaust_discharge_coeff: tuple = (0.8, 1.2)  # *U(a,b)
    # volumes and pipes
    dead_volume_1_m3: tuple = (0.7, 1.5)  # *U(a,b)
    dead_volume_2_m3: tuple = (0.7, 1.5)  # *U(a,b)
    tube_length_m: tuple = (0.5, 2.0)  # *U(a,b)
    # force task only: the compliant environment
    contact_position_m: tuple = (-0.02, 0.02)  # +U(a,b)
    contact_stiffness_n_per_m: tuple = (5.0e3, 5.0e4)  # =U(a,b)
    contact_damping_n_s_per_m: tuple = (0.0, 50.0)  # =U(a,b)
    # sensors and timing (not ActuatorParams fields; see SensorModel)
    position_noise_m: tuple = (0.0, 2.0e-5)  # =U(a,b), std of additive Gaussian noise
    velocity_noise_m_per_s: tuple = (0.0, 5.0e-3)  # =U(a,b)
    pressure_noise_pa: tuple = (0.0, 1.0e3)  # =U(a,b)
    force_noise_n: tuple = (0.0, 0.05)  # =U(a,b)
    latency_steps: tuple = (0, 2)  # =U{a..b} integer control samples of action delay
    # sensor models, off by default; drawn only when a < b, so (0, 0) leaves the rng stream as it was
    position_resolution_m: tuple = (0.0, 0.0)  # =U(a,b), encoder quantum of x; 0 = continuous
    pressure_lag_s: tuple = (0.0, 0.0)  # =U(a,b), time constant of both pressure sensors; 0 = no lag
    # rig physics, off by default: drawn only when a < b (else the nominal value stays, no draw)
    tube_diameter_m: tuple = (1.0, 1.0)  # *U(a,b), rig
    inlet_critical_pressure_ratio: tuple = (1.0, 1.0)  # *U(a,b), rig: ISO 6358 b, clipped below laminar_pressure_ratio
    exhaust_critical_pressure_ratio: tuple = (1.0, 1.0)  # *U(a,b), rig: ISO 6358 b, as the inlet's
    coil_time_constant_s: tuple = (1.0, 1.0)  # *U(a,b), rig
    solenoid_hysteresis_a: tuple = (1.0, 1.0)  # *U(a,b), rig
    spool_offset_m: tuple = (0.0, 0.0)  # +U(a,b), rig: clipped to +- spool_travel_m
    # compliant end stops, off by default: drawn only when a < b, and only on a compliant nominal
    stop_stiffness_n_per_m: tuple = (1.0, 1.0)  # *U(a,b), rig v2: clipped into [1e4, 1e8] N/m
    stop_damping_ratio: tuple = (0.0, 0.0)  # =U(a,b), rig v2: c_hs = 2 zeta sqrt(k_hs M) [-]

    def __post_init__(self) -> None:
        for f in fields(self):
            a, b = getattr(self, f.name)
            if not (math.isfinite(a) and math.isfinite(b) and a <= b):
                raise ValueError(f"RandomizationRanges.{f.name} = {(a, b)!r}: need finite a <= b")
        for name in SENSOR_MODEL_FIELDS:
            if getattr(self, name)[0] < 0.0:
                raise ValueError(f"RandomizationRanges.{name} = {getattr(self, name)!r}: need 0 <= a <= b")
        if self.latency_steps[0] < 0 or any(int(v) != v for v in self.latency_steps):
            raise ValueError(f"latency_steps = {self.latency_steps!r}: need integers >= 0")
        for name in (*RIG_SCALE, "stop_damping_ratio"):
            if getattr(self, name)[0] < 0.0:
                raise ValueError(f"RandomizationRanges.{name} = {getattr(self, name)!r}: need 0 <= a <= b")
        if self.stop_stiffness_n_per_m[0] <= 0.0:
            raise ValueError(
                f"RandomizationRanges.stop_stiffness_n_per_m = {self.stop_stiffness_n_per_m!r}: a factor on "
                "the nominal stiffness, need 0 < a <= b"
            )

    @classmethod
    def rig(cls) -> RandomizationRanges:
        """The rig-physics profile, around :meth:`ActuatorParams.rig <pneumatic_gym.params.ActuatorParams.rig>`
        (the env's ``ranges="rig"``; docs/results.md#rig-suite gives the source of each range).

        The defaults' ranges, except: friction narrowed to x0.8-1.25 for sigma_2, F_c and F_s so
        that the box's least passive corner stays passive with the rig's sigma_1 (no draw returns
        energy); the rig physics drawn (tube bore 2-4 mm, ISO 6358 b 0.21-0.45, coil lag 0.5-3 ms,
        hysteresis 0.5-4 % of 0.5 A, spool offset 5-20 um); one to two samples of latency; a 1-10 um
        encoder and a 0.5-2 ms pressure-sensor lag.
        """
        return cls(
            viscous_friction_n_s_per_m=(0.8, 1.25),
            coulomb_friction_n=(0.8, 1.25),
            static_friction_n=(0.8, 1.25),
            latency_steps=(1, 2),
            position_resolution_m=(1.0e-6, 1.0e-5),
            pressure_lag_s=(0.5e-3, 2.0e-3),
            tube_diameter_m=(0.8, 1.6),
            inlet_critical_pressure_ratio=(0.7, 1.5),
            exhaust_critical_pressure_ratio=(0.7, 1.5),
            coil_time_constant_s=(0.5, 3.0),
            solenoid_hysteresis_a=(0.25, 2.0),
            spool_offset_m=(-0.5e-5, 1.0e-5),
        )

    @classmethod
    def rig2(cls) -> RandomizationRanges:
        """The rig v2 profile, around the ``rig2`` preset (the env's ``ranges="rig2"``): the rig
        profile plus compliant end stops, k_hs from 2e5 to 2e6 N/m (x0.4-4 on the preset's 5e5)
        and a damping ratio zeta of 0.07-0.22, a no-pull restitution of about 0.8-0.55
        (docs/parameters.md#end-stops gives the sources)."""
        return dataclasses.replace(cls.rig(), stop_stiffness_n_per_m=(0.4, 4.0), stop_damping_ratio=(0.07, 0.22))


RANGE_PROFILES = {"default": RandomizationRanges, "rig": RandomizationRanges.rig, "rig2": RandomizationRanges.rig2}
"""The named randomization profiles the env takes as ``ranges=<name>``."""


def ranges_profile(name: str) -> RandomizationRanges:
    """The profile ``name`` of :data:`RANGE_PROFILES`; ValueError naming the valid ones."""
    if name not in RANGE_PROFILES:
        raise ValueError(f"ranges = {name!r}: unknown randomization profile; valid {list(RANGE_PROFILES)}")
    return RANGE_PROFILES[name]()


SCALE = (
    "bristle_stiffness_n_per_m",
    "bristle_damping_n_s_per_m",
    "viscous_friction_n_s_per_m",
    "coulomb_friction_n",
    "static_friction_n",
    "stribeck_velocity_m_per_s",
    "piston_seal_leak_area_m2",
    "rod_seal_leak_area_m2",
    "inlet_discharge_coeff",
    "exhaust_discharge_coeff",
    "dead_volume_1_m3",
    "dead_volume_2_m3",
    "tube_length_m",
)
OFFSET = ("inclination_rad", "supply_pressure_pa")
SET = ("load_mass_kg",)
CONTACT_OFFSET = ("contact_position_m",)
CONTACT_SET = ("contact_stiffness_n_per_m", "contact_damping_n_s_per_m")
RANDOMIZED_FIELDS = SCALE + OFFSET + SET + CONTACT_OFFSET + CONTACT_SET
"""ActuatorParams fields that may differ from nominal, in draw order."""


@dataclass(frozen=True)
class SensorModel:
    """Measurement noise stds (SI), the control latency and the sensor models of one episode.

    ``position_resolution_m`` [m]: the measured x (noise included) is rounded to this grid,
    as an encoder would; 0 = continuous. ``pressure_lag_s`` [s]: both pressure sensors follow
    the chamber pressure through a first-order lag of this time constant (then the noise is
    added); 0 = no lag.
    """

    position_noise_m: float = 0.0
    velocity_noise_m_per_s: float = 0.0
    pressure_noise_pa: float = 0.0
    force_noise_n: float = 0.0
    latency_steps: int = 0
    position_resolution_m: float = 0.0
    pressure_lag_s: float = 0.0

    def __post_init__(self) -> None:
        for name in SENSOR_MODEL_FIELDS:
            val = getattr(self, name)
            if not (math.isfinite(val) and val >= 0.0):
                raise ValueError(f"SensorModel.{name} = {val!r} is out of range: valid [0, inf)")

    def lag_gain(self, control_dt_s: float) -> float:
        """Per-control-step gain 1 - exp(-dt/tau) of the pressure lag [-]; 1.0 = no lag.

        The exact discretisation of dp_m/dt = (p - p_m)/tau for p held over the step.
        """
        return 1.0 if self.pressure_lag_s == 0.0 else -math.expm1(-control_dt_s / self.pressure_lag_s)

    def noise_std(self) -> np.ndarray:
        """float64[5]: stds of x, v, p1, p2, contact force (the order of the noise table)."""
        return np.array(
            [
                self.position_noise_m,
                self.velocity_noise_m_per_s,
                self.pressure_noise_pa,
                self.pressure_noise_pa,
                self.force_noise_n,
            ]
        )


def randomize_params(
    nominal: ActuatorParams, rng: np.random.Generator, ranges: RandomizationRanges, *, contact: bool
) -> ActuatorParams:
    """Episode parameters drawn around ``nominal``; pure given the rng state.

    ``contact`` draws the compliant environment (force task); otherwise those draws are
    still consumed but the nominal contact fields are kept. Values are clipped into the
    valid ranges of :class:`ActuatorParams` where a range could leave them.
    """
    u = rng.uniform(size=len(RANDOMIZED_FIELDS))
    ch = {}
    factors = {}
    for j, name in enumerate(RANDOMIZED_FIELDS):
        a, b = getattr(ranges, name)
        draw = a + (b - a) * u[j]
        base = getattr(nominal, name)
        if name in SCALE:
            ch[name] = base * draw
            factors[name] = draw
        elif name in OFFSET:
            ch[name] = base + draw
        elif name in SET or (contact and name in CONTACT_SET):
            ch[name] = draw
        elif contact:  # contact offset
            ch[name] = base + draw
    ch["static_friction_n"] = max(ch["static_friction_n"], ch["coulomb_friction_n"])
    ch["inclination_rad"] = min(max(ch["inclination_rad"], -math.pi / 2), math.pi / 2)
    ch["supply_pressure_pa"] = max(ch["supply_pressure_pa"], 1.05 * nominal.ambient_pressure_pa)
    for name in ("inlet_discharge_coeff", "exhaust_discharge_coeff"):
        ch[name] = min(ch[name], 1.0)
    if nominal.valve_flow_model == 1.0:  # ISO 6358 valves: the c_d factors scale the conductances C
        for cd, c in ISO_CONDUCTANCE_OF.items():
            ch[c] = min(getattr(nominal, c) * factors[cd], PARAMETER_TABLE[c].hi)
    ch.update(_rig_draws(nominal, rng, ranges))
    return nominal.replace(**ch)  # the compliant stops: stop_draws, the episode's last draw


def _rig_draws(nominal: ActuatorParams, rng: np.random.Generator, ranges: RandomizationRanges) -> dict:
    """The rig-physics fields with a non-degenerate range (one uniform vector, none if no such
    range: the default stream stays as it was), clipped into their valid ranges."""
    active = [n for n in RIG_FIELDS if getattr(ranges, n)[1] > getattr(ranges, n)[0]]
    if not active:
        return {}
    u = rng.uniform(size=len(active))
    ch = {}
    for name, uj in zip(active, u):
        a, b = getattr(ranges, name)
        draw = a + (b - a) * uj
        v = getattr(nominal, name) * draw if name in RIG_SCALE else getattr(nominal, name) + draw
        spec = PARAMETER_TABLE[name]
        ch[name] = min(max(v, spec.lo), spec.hi)
    for name in ("inlet_critical_pressure_ratio", "exhaust_critical_pressure_ratio"):
        if name in ch:  # b < laminar_pressure_ratio
            ch[name] = min(ch[name], 0.99 * nominal.laminar_pressure_ratio)
    if "spool_offset_m" in ch:
        ch["spool_offset_m"] = min(max(ch["spool_offset_m"], -nominal.spool_travel_m), nominal.spool_travel_m)
    if "tube_diameter_m" in ch:
        ch["tube_diameter_m"] = max(ch["tube_diameter_m"], 1e-6)  # (0, hi]: open at 0
    return ch


def stop_draws(nominal: ActuatorParams, rng: np.random.Generator, ranges: RandomizationRanges, mass_kg: float) -> dict:
    """The compliant-stop fields of :data:`STOP_FIELDS` with a non-degenerate range (one uniform
    vector, none if no such range), on a nominal with compliant stops only (a rigid stop has no
    stiffness to scale and takes no damping: then nothing is drawn); ``mass_kg``: the episode's
    moving mass M, piston plus drawn load. The env draws them after everything else of an episode
    (:func:`pneumatic_gym.envs.episode.draw_episode`), so that a profile with stop ranges draws
    the same plant, sensors, start and noise as the one without them, plus a bumper."""
    active = [n for n in STOP_FIELDS if getattr(ranges, n)[1] > getattr(ranges, n)[0]]
    if not active or nominal.stop_stiffness_n_per_m == 0.0:
        return {}
    u = dict(zip(active, rng.uniform(size=len(active))))

    def draw(name: str) -> float:
        a, b = getattr(ranges, name)
        return a + (b - a) * u[name]

    ch = {}
    if "stop_stiffness_n_per_m" in u:
        k = nominal.stop_stiffness_n_per_m * draw("stop_stiffness_n_per_m")
        ch["stop_stiffness_n_per_m"] = min(
            max(k, STOP_STIFFNESS_MIN_N_PER_M), PARAMETER_TABLE["stop_stiffness_n_per_m"].hi
        )
    if "stop_damping_ratio" in u:
        k = ch.get("stop_stiffness_n_per_m", nominal.stop_stiffness_n_per_m)
        c = 2.0 * draw("stop_damping_ratio") * math.sqrt(k * mass_kg)
        ch["stop_damping_n_s_per_m"] = min(c, PARAMETER_TABLE["stop_damping_n_s_per_m"].hi)
    return ch


def sample_sensor(rng: np.random.Generator, ranges: RandomizationRanges) -> SensorModel:
    """Noise stds and latency of one episode; pure given the rng state."""
    u = rng.uniform(size=4)
    names = ("position_noise_m", "velocity_noise_m_per_s", "pressure_noise_pa", "force_noise_n")
    vals = {
        n: getattr(ranges, n)[0] + (getattr(ranges, n)[1] - getattr(ranges, n)[0]) * u[j] for j, n in enumerate(names)
    }
    lo, hi = ranges.latency_steps
    latency = int(rng.integers(int(lo), int(hi) + 1))
    for n in SENSOR_MODEL_FIELDS:  # no draw for a degenerate range: the default stream stays as it was
        a, b = getattr(ranges, n)
        vals[n] = a + (b - a) * rng.uniform() if b > a else float(a)
    return SensorModel(**vals, latency_steps=latency)


def least_passive_corner(nominal: ActuatorParams, ranges: RandomizationRanges) -> SimpleNamespace:
    """The four LuGre values (ActuatorParams names, SI) of the friction box's least passive corner.

    The margin sigma_2 F_c / (F_s - F_c) - sigma_1 falls with sigma_1 and F_s and rises with
    sigma_2 and F_c, so this one corner (sigma_1 and F_s at their top, sigma_2 and F_c at
    their bottom) is passive only if every draw is. A plain namespace, not ActuatorParams:
    a corner may lie outside the single-field ranges that a draw is never asked to meet.
    """
    top = {"bristle_damping_n_s_per_m": 1, "viscous_friction_n_s_per_m": 0, "coulomb_friction_n": 0}
    ch = {n: getattr(nominal, n) * getattr(ranges, n)[i] for n, i in top.items()}
    ch["static_friction_n"] = max(nominal.static_friction_n * ranges.static_friction_n[1], ch["coulomb_friction_n"])
    return SimpleNamespace(**ch)


def max_tube_length_m(nominal: ActuatorParams, ranges: RandomizationRanges) -> float:
    """Longest tube a draw can give (sizes the pipe history of a batch up front)."""
    return nominal.tube_length_m * max(ranges.tube_length_m[1], 1.0)


def privileged_scales(nominal: ActuatorParams, ranges: RandomizationRanges) -> dict[str, float]:
    """A fixed SI scale per randomized field so that value / scale is about in [0, 1]."""
    out = {}
    for name in RANDOMIZED_FIELDS:
        a, b = getattr(ranges, name)
        base = abs(getattr(nominal, name))
        if name in SCALE:
            s = base * max(abs(a), abs(b))
        elif name in OFFSET or name in CONTACT_OFFSET:
            s = base + max(abs(a), abs(b))
        else:
            s = max(abs(a), abs(b), base)
        out[name] = s if s > 0.0 else 1.0
    return out


def ranges_to_dict(ranges: RandomizationRanges) -> dict[str, list]:
    """The JSON form of ``ranges`` (every field as ``[a, b]``), what the env takes as ``ranges=``."""
    return {f.name: list(getattr(ranges, f.name)) for f in fields(ranges)}


def ranges_from_dict(data, where: str = "ranges") -> RandomizationRanges:
    """RandomizationRanges from its JSON form (some or all fields; the others default);
    ValueError naming ``where`` and the field."""
    if not isinstance(data, dict):
        raise ValueError(f"{where}: expected a JSON object {{field: [a, b]}}, got {type(data).__name__}")
    valid = [f.name for f in fields(RandomizationRanges)]
    bad = sorted(set(data) - set(valid))
    if bad:
        raise ValueError(f"{where}: unknown randomization field(s) {bad}; valid: {valid}")
    out = {}
    for name, v in data.items():
        if (
            not isinstance(v, (list, tuple))
            or len(v) != 2
            or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v)
        ):
            raise ValueError(f"{where}: {name} = {v!r}: expected a pair [a, b] of numbers, a <= b")
        out[name] = tuple(v)
    try:
        return RandomizationRanges(**out)
    except ValueError as exc:
        raise ValueError(f"{where}: {exc}") from None


def load_ranges(path: Path | str) -> RandomizationRanges:
    """A randomization JSON file (e.g. the ``randomization.json`` of ``python -m pneumatic_gym.identify fit``)."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{path}: no such randomization file")
    try:
        data = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path}: not valid JSON ({exc})") from None
    return ranges_from_dict(data, str(path))


def save_ranges(ranges: RandomizationRanges, path: Path | str) -> Path:
    """Write :func:`ranges_to_dict` of ``ranges`` as JSON (atomically)."""
    path = Path(path)
    atomic_write_text(path, json.dumps(ranges_to_dict(ranges), indent=1) + "\n")
    return path
