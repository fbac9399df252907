"""The rig-physics suite: deterministic, versioned, suite v1's references on plants whose rig
physics is on and whose LuGre friction is passive; suite v1 itself unchanged."""

from __future__ import annotations

import hashlib
import json
import warnings

import gymnasium as gym
import numpy as np
import pytest

from pneumatic_gym import ActuatorParams
from pneumatic_gym.benchmark import rig_suite
from pneumatic_gym.benchmark.suite import SUITE_SEED, SUITE_VERSION, build_suite
from pneumatic_gym.envs.randomization import (
    STOP_FIELDS,
    RandomizationRanges,
    least_passive_corner,
    ranges_from_dict,
    ranges_to_dict,
)
from pneumatic_gym.physics.friction import PassivityWarning

ENV_IDS = ("ServoPneumatic-v0", "ServoPneumaticForce-v0")


def sin_kernel() -> str:
    """Which float64 ``np.sin`` numpy runs here: ``"avx512"`` (its SVML kernel, on CPUs with
    AVX512_SKX) or ``"libm"`` (the C library's, elsewhere). The two differ in the last ulp of some
    values, so the sine and chirp references of a suite are bit-identical only between machines
    of one kind; everything else a suite holds is the same on both."""
    from numpy._core._multiarray_umath import __cpu_features__

    return "avx512" if __cpu_features__.get("AVX512_SKX") else "libm"


V1_DIGEST = {
    ("ServoPneumatic-v0", "avx512"): "2a94cffe36970c34",
    ("ServoPneumaticForce-v0", "avx512"): "aef7f4b948fa5c00",
    ("ServoPneumatic-v0", "libm"): "8f5782f98b62fd73",
    ("ServoPneumaticForce-v0", "libm"): "7cc82c870ec755a4",
}
"""sha256[:16] of :func:`digest` of ``build_suite(env_id)`` as base commit 9e0f5d9 built it on an
AVX-512 machine (the digests every session until 2026-12-24 checked), and as 1e785e3 built it on
an AVX2 machine without AVX-512 (first seen 2026-12-24): guards the identity of suite v1 (names, seeds, env kwargs, reference values, x0,
params), bit for bit on each kind of machine."""
V1_STRUCTURE = {"ServoPneumatic-v0": "c59a44cd21c48670", "ServoPneumaticForce-v0": "8082556c946ab3eb"}
""":func:`digest` of suite v1 without its reference values: uniform draws and arithmetic only, no
transcendental function, so the same on every machine."""
RIG_V1_STRUCTURE = {"ServoPneumatic-v0": "d8a3ffe5352d8277", "ServoPneumaticForce-v0": "e13f913ea3cbc81a"}
""":func:`digest` of rig suite v1 without its reference values (v1's, by
``test_rig_suite_has_v1s_references``) as 8246f1c built it, the last commit before rig suite v2."""


def _canon(x):
    if isinstance(x, np.ndarray):
        return {"array": x.dtype.str, "shape": list(x.shape), "hex": x.tobytes().hex()}
    if isinstance(x, dict):
        return {k: _canon(v) for k, v in sorted(x.items())}
    if isinstance(x, (list, tuple)):
        return [_canon(v) for v in x]
    if isinstance(x, float):
        return float.hex(x)
    return x


BASE_FIELDS = 54
"""ActuatorParams fields at the digest's base 9e0f5d9 (layout.NP then). A field added since is an
option whose default computes what the base computed (the behaviour fingerprint holds it to that):
left at its default, it is no part of a suite's identity, so the digest skips it."""
_DEFAULTS = ActuatorParams().to_dict()
_LATER = frozenset(ActuatorParams.field_names()[BASE_FIELDS:])


def _without_later_defaults(x):
    if isinstance(x, dict):
        return {k: _without_later_defaults(v) for k, v in x.items() if not (k in _LATER and v == _DEFAULTS[k])}
    if isinstance(x, (list, tuple)):
        return type(x)(_without_later_defaults(v) for v in x)
    return x


def _without_later_ranges(kw: dict) -> dict:
    """env kwargs without the randomization ranges added since 8246f1c (the compliant stops'),
    while at their defaults: fields that draw nothing are no part of a suite's identity."""
    if not isinstance(kw.get("ranges"), dict):
        return kw
    default = ranges_to_dict(RandomizationRanges())
    ranges = {k: v for k, v in kw["ranges"].items() if not (k in STOP_FIELDS and list(v) == default[k])}
    return {**kw, "ranges": ranges}


def digest(scenarios, references: bool = True) -> str:
    """sha256[:16] of every scenario's name, plant, seed, env kwargs and reset options;
    ``references=False`` leaves out the reference values (the part that depends on numpy's sin kernel)."""

    def options(s):
        opts = _without_later_defaults(s.episode.options)
        if not references:
            opts = {**opts, "reference": {k: v for k, v in opts["reference"].items() if k != "values"}}
        return opts

    rows = [
        [
            s.name,
            s.kind,
            s.plant,
            s.episode.seed,
            _canon(_without_later_defaults(_without_later_ranges(s.episode.env_kwargs))),
            _canon(options(s)),
        ]
        for s in scenarios
    ]
    return hashlib.sha256(json.dumps(rows, sort_keys=True).encode()).hexdigest()[:16]


@pytest.fixture(scope="module", params=ENV_IDS)
def suites(request):
    env_id = request.param
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PassivityWarning)  # the paper preset of suite v1
        v1 = build_suite(env_id)
    return env_id, v1, rig_suite.build_rig_suite(env_id)


def test_suite_v1_is_unchanged(suites):
    env_id, v1, _ = suites
    assert SUITE_VERSION == 1 and SUITE_SEED == 7_771_001
    assert digest(v1, references=False) == V1_STRUCTURE[env_id]
    assert digest(v1) == V1_DIGEST[env_id, sin_kernel()]


def test_rig_suite_v1_is_unchanged_deterministic_and_versioned(suites):
    env_id, _, rig = suites
    assert rig_suite.RIG_SUITE_VERSION == 1 and rig_suite.RIG_SUITE_SEED != SUITE_SEED
    assert rig_suite.RIG_SUITES["rig"].version == 1 and rig_suite.RIG_SUITES["rig"].seed == rig_suite.RIG_SUITE_SEED
    assert digest(rig_suite.build_rig_suite(env_id)) == digest(rig)
    assert digest(rig, references=False) == RIG_V1_STRUCTURE[env_id]
    assert len(rig) == 60 and {s.plant for s in rig} == {"nominal", "hard", "light", "rand-0", "rand-1"}


def test_rig_suite_has_v1s_references(suites):
    """Same names, kinds, start positions and reference values, scenario by scenario."""
    _, v1, rig = suites
    assert [s.name for s in rig] == [s.name for s in v1] and [s.kind for s in rig] == [s.kind for s in v1]
    for a, b in zip(v1, rig):
        assert a.episode.options.get("x0_m") == b.episode.options.get("x0_m")
        assert np.array_equal(a.episode.options["reference"]["values"], b.episode.options["reference"]["values"])


def _bound(p) -> float:
    """Barabanov & Ortega (2000), independently of physics.friction: sigma_2 F_c / (F_s - F_c)."""
    s2, f_c, f_s = p.viscous_friction_n_s_per_m, p.coulomb_friction_n, p.static_friction_n
    return np.inf if f_s <= f_c else s2 * f_c / (f_s - f_c)


def test_every_rig_plant_has_the_rig_physics_on_and_is_passive(suites):
    _, _, rig = suites
    for s in rig[:: len(rig) // 5]:  # one scenario per plant
        p = ActuatorParams.from_dict(s.episode.options["params"])
        assert p.valve_flow_model == 1.0 and p.tube_model == 1.0 and p.tube_length_m > 0.1, s.plant
        assert p.inlet_critical_pressure_ratio < 0.528 and p.exhaust_critical_pressure_ratio < 0.528, s.plant
        assert p.coil_time_constant_s > 0 and p.solenoid_hysteresis_a > 0 and p.spool_offset_m != 0, s.plant
        assert p.bristle_damping_n_s_per_m <= _bound(p), s.plant
        ranges = ranges_from_dict(s.episode.env_kwargs["ranges"])
        assert ranges.position_resolution_m[0] > 0 and ranges.pressure_lag_s[0] > 0, s.plant
        assert ranges.latency_steps[0] >= 1, s.plant
        corner = least_passive_corner(ActuatorParams.rig(), ranges)
        assert corner.bristle_damping_n_s_per_m <= _bound(corner), s.plant


def test_no_rig_plant_warns(suites):
    """Each plant's env, built and reset as the benchmark does, raises no PassivityWarning."""
    env_id, _, rig = suites
    with warnings.catch_warnings():
        warnings.simplefilter("error", PassivityWarning)
        for s in rig[:: len(rig) // 5]:
            env = gym.make(env_id, **s.episode.env_kwargs)
            _, info = env.reset(seed=s.episode.seed, options=s.episode.options)
            sensor = info["sensor"]
            assert sensor["latency_steps"] >= 1 and sensor["position_resolution_m"] > 0 and sensor["pressure_lag_s"] > 0
            env.close()


def test_sim_to_real_pairs_scenarios_and_divides_the_means():
    rows_v1 = {
        "pid": [
            {"scenario": "a", "rmse": 1.0, "itae": 2.0, "fault": False},
            {"scenario": "b", "rmse": 3.0, "itae": 2.0, "fault": False},
        ]
    }
    rows_rig = {
        "pid": [
            {"scenario": "a", "rmse": 2.0, "itae": 4.0, "fault": False},
            {"scenario": "b", "rmse": 6.0, "itae": 1.0, "fault": True},
        ]
    }
    gap = rig_suite.sim_to_real(rows_rig, rows_v1)["pid"]
    assert gap["rmse_ratio"] == pytest.approx(2.0) and gap["rmse_paired"] == pytest.approx(2.0)
    assert gap["itae_ratio"] == pytest.approx(1.25) and gap["itae_paired"] == pytest.approx(1.0)
    assert gap["faults_rig"] == 1 and gap["faults_v1"] == 0
    with pytest.raises(ValueError, match="do not pair"):
        rig_suite.sim_to_real(rows_rig, {"pid": rows_v1["pid"][::-1]})


@pytest.fixture(scope="module", params=ENV_IDS)
def rig_pair(request):
    env_id = request.param
    return env_id, rig_suite.build_rig_suite(env_id), rig_suite.build_rig_suite(env_id, suite="rig2")


def _zeta(p) -> float:
    """Damping ratio of the moving mass (piston and load) on the bumper, c / (2 sqrt(k M))."""
    return p.stop_damping_n_s_per_m / (2.0 * np.sqrt(p.stop_stiffness_n_per_m * (p.piston_mass_kg + p.load_mass_kg)))


def test_rig_suite_v2_is_rig_v1_with_compliant_stops(rig_pair):
    """Versioned beside v1, deterministic, the same plants but for the stops, and every plant's
    bumper inside the profile's box: k_hs 2e5-2e6 N/m, zeta 0.07-0.22 (hard: stiffest, least damped)."""
    env_id, rig1, rig2 = rig_pair
    d = rig_suite.RIG_SUITES["rig2"]
    assert d.version == 2 and d.preset == "rig2" and d.profile == "rig2"
    assert digest(rig_suite.build_rig_suite(env_id, suite="rig2")) == digest(rig2)
    assert [s.name for s in rig2] == [s.name for s in rig1]
    stops = ("stop_stiffness_n_per_m", "stop_damping_n_s_per_m")
    for a, b in zip(rig1[:: len(rig1) // 5], rig2[:: len(rig2) // 5]):
        pa, pb = a.episode.options["params"], b.episode.options["params"]
        assert {k: v for k, v in pa.items() if k not in stops} == {k: v for k, v in pb.items() if k not in stops}
        assert pa["stop_stiffness_n_per_m"] == 0.0  # rig v1: rigid stops
        p = ActuatorParams.from_dict(pb)
        assert 2e5 * (1 - 1e-12) <= p.stop_stiffness_n_per_m <= 2e6 * (1 + 1e-12), b.plant
        if b.plant != "nominal":
            assert 0.07 - 1e-12 <= _zeta(p) <= 0.22 + 1e-12, b.plant
        ranges = ranges_from_dict(b.episode.env_kwargs["ranges"])
        assert ranges.stop_stiffness_n_per_m == (0.4, 4.0) and ranges.stop_damping_ratio == (0.07, 0.22)
        assert ActuatorParams.from_dict(b.episode.env_kwargs["nominal_params"]) == ActuatorParams.rig2()
    hard = ActuatorParams.from_dict(next(s for s in rig2 if s.plant == "hard").episode.options["params"])
    assert hard.stop_stiffness_n_per_m == pytest.approx(2e6) and _zeta(hard) == pytest.approx(0.07)


def test_rig_suite_v2_plants_press_into_their_bumpers():
    """The stops are really on: on the rig v2 nominal plant (position task), full drive into the
    cap end pushes the piston past +L/2 by F / k_hs (static penetration), where the rigid v1 stop
    holds it at L/2."""
    env_id, out = "ServoPneumatic-v0", {}
    for name in ("rig", "rig2"):
        s = next(s for s in rig_suite.build_rig_suite(env_id, suite=name) if s.plant == "nominal")
        env = gym.make(env_id, **s.episode.env_kwargs)
        env.reset(seed=s.episode.seed, options={"params": s.episode.options["params"], "x0_m": 0.0})
        for _ in range(600):
            _, _, term, trunc, info = env.step(np.array([1.0, -1.0], np.float32))
        out[name] = info
        env.close()
    p = ActuatorParams.rig2()
    half = p.stroke_m / 2
    assert out["rig"]["x_m"] == pytest.approx(half, abs=1e-9)
    a1, a2 = np.pi * p.bore_diameter_m**2 / 4, np.pi * (p.bore_diameter_m**2 - p.rod_diameter_m**2) / 4
    f_net = out["rig2"]["p1_pa"] * a1 - out["rig2"]["p2_pa"] * a2 - p.ambient_pressure_pa * (a1 - a2)
    penetration = out["rig2"]["x_m"] - half
    assert penetration > 0
    # static balance: the bumper's k x carries the net pressure force, up to the seal's friction
    assert abs(p.stop_stiffness_n_per_m * penetration - f_net) <= p.static_friction_n * 1.25


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_rig_suite_v2_episodes_pair_with_rig_v1s(env_id):
    """Reset as the benchmark resets them, each rig v2 scenario starts where its rig v1 twin
    does (same sensors, same first observation) on a plant that differs only by its bumper."""
    r1, r2 = rig_suite.build_rig_suite(env_id), rig_suite.build_rig_suite(env_id, suite="rig2")
    for a, b in zip(r1[::7], r2[::7]):
        out = []
        for sc in (a, b):
            env = gym.make(env_id, **sc.episode.env_kwargs)
            obs, info = env.reset(seed=sc.episode.seed, options=sc.episode.options)
            out.append((obs, info["sensor"], env.unwrapped.params))
            env.close()
        assert np.array_equal(out[0][0], out[1][0]) and out[0][1] == out[1][1], b.name
        assert out[0][2].stop_stiffness_n_per_m == 0.0 < out[1][2].stop_stiffness_n_per_m, b.name
