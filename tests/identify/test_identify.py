"""System identification from logs: log checks, replay, design, fit on synthetic logs, CLI, train.py.

The synthetic logs come from ``synth.hidden_params()`` (the paper preset with other
friction, leaks, valve coefficients and a 0.25 kg load), with sensor noise, quantization
and one sample of unmodelled delay; targets are the issue's: a held-out log (other
excitation, other seed) replayed within 1 mm RMS in position and 2 % of p_sup in pressure.
"""

import json

import gymnasium as gym
import numpy as np
import pytest

import pneumatic_gym as pg
from pneumatic_gym.identify import (
    DEFAULT_FIT,
    LogError,
    default_fit,
    design,
    fit,
    hidden_params,
    read_log,
    rms_errors,
    synth_log,
    validate,
)
from pneumatic_gym.identify.__main__ import main as identify_main
from pneumatic_gym.identify.sim import replay
from pneumatic_gym.identify.synth import HIDDEN_CHANGES

SHORT_S = 3.0
FIELDS = [
    "coulomb_friction_n",
    "viscous_friction_n_s_per_m",
    "inlet_discharge_coeff",
    "exhaust_discharge_coeff",
    "load_mass_kg",
    "piston_seal_leak_area_m2",
]
# stated recovery tolerances (relative to the hidden value) for the short-log fit
TOLERANCE = {
    "coulomb_friction_n": 0.15,
    "viscous_friction_n_s_per_m": 0.25,
    "inlet_discharge_coeff": 0.10,
    "exhaust_discharge_coeff": 0.10,
    "load_mass_kg": 0.25,
    "piston_seal_leak_area_m2": 1.0,
}


@pytest.fixture(scope="module")
def logs():
    return {"train": synth_log(duration_s=SHORT_S, seed=1), "heldout": synth_log(duration_s=SHORT_S, seed=2)}


@pytest.fixture(scope="module")
def result(logs):
    return fit([logs["train"]], names=FIELDS, maxiter=8, popsize=24, polish_nfev=20, global_seconds=None)


def _raw(n=50, dt=1e-3):
    t = np.arange(n) * dt
    return {
        "t_s": t,
        "i1_a": np.full(n, 0.1),
        "i2_a": np.full(n, -0.1),
        "x_m": np.zeros(n),
        "p1_pa": np.full(n, 2e5),
        "p2_pa": np.full(n, 2e5),
    }


# ---------------------------------------------------------------- parameters file
def test_params_save_load_roundtrip_and_env_takes_them(tmp_path):
    p = hidden_params()
    p.save(tmp_path / "params.json")
    q = pg.ActuatorParams.load(tmp_path / "params.json")
    assert q == p
    env = gym.make("ServoPneumatic-v0", nominal_params=q)
    assert env.unwrapped.nominal_params == p
    env2 = gym.make("ServoPneumatic-v0", nominal_params=json.loads((tmp_path / "params.json").read_text()))
    assert env2.unwrapped.nominal_params == p


# ---------------------------------------------------------------- log checks
@pytest.mark.parametrize(
    "edit, needle",
    [
        (lambda d: d.pop("x_m"), "missing required column(s) ['x_m']"),
        (
            lambda d: d.__setitem__("t_s", np.r_[d["t_s"][:10], d["t_s"][9], d["t_s"][11:]]),
            "not strictly increasing at data row 10",
        ),
        (lambda d: d["t_s"].__setitem__(slice(20, None), d["t_s"][20:] + 5e-4), "uneven sampling"),
        (lambda d: d["i1_a"].__setitem__(7, np.nan), "'i1_a' has a NaN/inf (or empty field) in data row 7"),
        (lambda d: d["x_m"].__setitem__(3, 150.0), "'x_m', data row 3"),  # mm: 150 mm read as 150 m
        (lambda d: d.__setitem__("p1_pa", d["p1_pa"] / 1e5), "'p1_pa', data row 0"),  # bar
        (lambda d: d.__setitem__("i2_a", d["i2_a"] * 1e3), "'i2_a', data row 0"),  # mA
        (lambda d: d.pop("p2_pa"), "both p1_pa and p2_pa"),
        (lambda d: d.__setitem__("x_mm", d["x_m"]), "unknown column(s) ['x_mm']"),
    ],
)
def test_bad_logs_get_errors_naming_column_and_row(edit, needle):
    raw = _raw()
    edit(raw)
    with pytest.raises(LogError) as e:
        validate(raw)
    assert needle in str(e.value)


def test_csv_roundtrip_and_csv_errors(tmp_path, logs):
    from pneumatic_gym.identify import write_log

    path = write_log(logs["train"], tmp_path / "log.csv")
    back = read_log(path)
    assert np.allclose(back.x_m, logs["train"].x_m, atol=1e-9) and back.has_pressures
    npz = read_log(write_log(logs["train"], tmp_path / "log.npz"))
    assert np.array_equal(npz.p2_pa, logs["train"].p2_pa) and npz.sample_dt_s == pytest.approx(1e-3)
    (tmp_path / "bad.csv").write_text("t_s,i1_a,i2_a,x_m\n0,0,0,0\n0.001,0,zero,0\n0.002,0,0,0\n")
    with pytest.raises(LogError, match="column 'i2_a', data row 1: 'zero' is not a number"):
        read_log(tmp_path / "bad.csv")


# ---------------------------------------------------------------- replay = public simulate
def test_batched_replay_equals_simulate_with_held_currents():
    p = pg.ActuatorParams.paper()
    n, dt = 200, 1e-3
    rng = np.random.default_rng(0)
    cur = np.repeat(rng.uniform(-0.3, 0.3, (n // 20, 2)), 20, axis=0)
    tr = pg.simulate(
        p,
        (n - 1) * dt,
        lambda t: tuple(cur[min(n - 1, int(round(t / dt)))]),
        sample_dt_s=dt,
        x0_m=0.01,
        p1_0_pa=3e5,
        p2_0_pa=2.5e5,
    )
    r = replay([p, p.replace(load_mass_kg=1.0)], cur, dt, x0_m=0.01, p1_0_pa=3e5, p2_0_pa=2.5e5)
    np.testing.assert_allclose(r.x[0], tr.x, rtol=0, atol=1e-12)
    np.testing.assert_allclose(r.p2[0], tr.p2, rtol=1e-12)
    assert not np.allclose(r.x[1], tr.x)  # each row is its own parameter set


# ---------------------------------------------------------------- design
def test_design_is_safe_on_nominal_and_hidden_plants(tmp_path):
    limit = 0.5
    for plant in (pg.ActuatorParams.paper(), hidden_params()):
        d = design(SHORT_S, seed=3, params=plant, max_current_a=limit)
        assert max(np.abs(d.i1_a).max(), np.abs(d.i2_a).max()) <= limit
        assert d.at_stop_fraction < 0.05
        assert np.ptp(d.x_nominal_m) > 0.2 * plant.stroke_m  # it moves: informative
    assert identify_main(["design", str(tmp_path / "d.csv"), "--duration-s", "1"]) == 0
    head = (tmp_path / "d.csv").read_text().splitlines()[0]
    assert head == "t_s,i1_a,i2_a,x_ref_m,dither_a"


# ---------------------------------------------------------------- the fit
def test_short_log_fit_reproduces_a_heldout_log_and_recovers_the_hidden_fields(logs, result):
    hidden = hidden_params()
    base_err = rms_errors(logs["heldout"], pg.ActuatorParams.paper())
    assert base_err["x_mm"] > 2.0  # the paper preset does not reproduce the hidden plant
    err = rms_errors(logs["heldout"], result.params)
    assert err["x_mm"] < 1.0
    assert err["p1_pct"] < 2.0 and err["p2_pct"] < 2.0
    for f in result.fields:
        true = getattr(hidden, f.name)
        assert abs(f.value - true) <= TOLERANCE[f.name] * true, (f.name, f.value, true)
        assert f.verdict == "identifiable", (f.name, f.verdict)
        assert f.std > 0
    # fields left out of the fit keep the base values, not the hidden ones
    assert result.params.rod_seal_leak_area_m2 == pg.ActuatorParams.paper().rod_seal_leak_area_m2
    assert set(FIELDS) <= set(HIDDEN_CHANGES)


def test_fit_is_reproducible_and_flags_unidentifiable_fields(logs):
    # the rod sees only the moving mass M = M_p + M_l: piston and load mass are not separable
    kw = dict(
        names=["piston_mass_kg", "load_mass_kg", "coulomb_friction_n"],
        maxiter=2,
        popsize=8,
        polish_nfev=4,
        global_seconds=1.0,
    )
    a = fit([logs["train"].head(1.5)], **kw)
    b = fit([logs["train"].head(1.5)], **kw)
    assert a.params == b.params
    f = {f.name: f for f in a.fields}
    for name in ("piston_mass_kg", "load_mass_kg"):
        assert f[name].verdict != "identifiable", (name, f[name])
    assert f["piston_mass_kg"].corr_with == "load_mass_kg" and f["piston_mass_kg"].max_corr > 0.95


def test_bad_fit_fields_are_named():
    lg = synth_log(duration_s=0.2, seed=0)
    with pytest.raises(ValueError, match="'coulomb_friction' is not an ActuatorParams field"):
        fit([lg], names=["coulomb_friction"], maxiter=0)
    with pytest.raises(ValueError, match="load_mass_kg.*empty search box"):
        fit([lg], names=["load_mass_kg"], bounds={"load_mass_kg": (-2.0, -1.0)}, maxiter=0)
    with pytest.raises(ValueError, match="delay_samples = -1"):
        fit([lg], names=["load_mass_kg"], delay_samples=-1, maxiter=0)
    with pytest.raises(ValueError, match="'tube_model' is a model switch"):
        fit([lg], names=["tube_model"], maxiter=0)


def test_reported_value_is_the_saved_one_where_the_fit_projects_it():
    """F_s searched below F_c is raised to F_c in params.json; the report says that value."""
    lg = synth_log(duration_s=0.3, seed=0)
    res = fit([lg], names=["static_friction_n"], bounds={"static_friction_n": (0.1, 0.5)}, maxiter=0, polish_nfev=2)
    (f,) = res.fields
    assert f.value == res.params.static_friction_n == res.params.coulomb_friction_n
    assert "raised to F_c" in f.verdict


def test_default_fit_follows_the_base_valve_form():
    paper = pg.ActuatorParams.paper()
    assert default_fit(paper) == DEFAULT_FIT
    iso = default_fit(paper.replace(valve_flow_model=1.0))
    assert "inlet_discharge_coeff" not in iso and "exhaust_discharge_coeff" not in iso
    assert {"inlet_sonic_conductance_m3_per_s_pa", "exhaust_critical_pressure_ratio"} <= set(iso)
    assert set(DEFAULT_FIT) - set(iso) == {"inlet_discharge_coeff", "exhaust_discharge_coeff"}


def test_option_fields_are_identified_from_logs():
    """A plant with a 5 ms coil lag and ISO 6358 valves (C 20 % above the mapped default): a
    fit from the paper's c_d-free ISO base recovers both from a 2 s log with pressures."""
    base = pg.ActuatorParams.paper().replace(valve_flow_model=1.0)
    c_true = 1.2 * base.inlet_sonic_conductance_m3_per_s_pa
    hidden = base.replace(coil_time_constant_s=0.005, inlet_sonic_conductance_m3_per_s_pa=c_true)
    lg = synth_log(hidden, duration_s=2.0, seed=3)
    names = ["coil_time_constant_s", "inlet_sonic_conductance_m3_per_s_pa"]
    res = fit([lg], base, names, maxiter=6, popsize=12, polish_nfev=15, global_seconds=None)
    got = {f.name: f.value for f in res.fields}
    assert got["coil_time_constant_s"] == pytest.approx(0.005, rel=0.2)
    assert got["inlet_sonic_conductance_m3_per_s_pa"] == pytest.approx(c_true, rel=0.05)


# ---------------------------------------------------------------- CLI and train.py
def test_cli_synth_identify_then_train_uses_the_fitted_nominal(tmp_path):
    log = tmp_path / "rig.csv"
    assert identify_main(["synth", str(log), "--duration-s", "1.5", "--seed", "4"]) == 0
    out = tmp_path / "ident"
    assert (
        identify_main(
            [
                "fit",
                str(log),
                "--out",
                str(out),
                "--fit",
                "inlet_discharge_coeff,exhaust_discharge_coeff",
                "--maxiter",
                "2",
                "--popsize",
                "8",
                "--polish-nfev",
                "8",
            ]
        )
        == 0
    )
    for f in ("params.json", "randomization.json", "report.md", "fit.json", "fit_rig.png"):
        assert (out / f).exists(), f
    fitted = pg.ActuatorParams.load(out / "params.json")
    report = (out / "report.md").read_text()
    assert "`inlet_discharge_coeff`" in report and "position RMS [mm]" in report
    assert "## Randomization for training (randomization.json)" in report
    assert fitted.inlet_discharge_coeff != pg.ActuatorParams.paper().inlet_discharge_coeff
    from pneumatic_gym.envs.randomization import RandomizationRanges, load_ranges, ranges_to_dict

    ranges = load_ranges(out / "randomization.json")
    derived = {r["name"]: r for r in json.loads((out / "fit.json").read_text())["randomization"]["fields"]}
    assert set(derived) == {"inlet_discharge_coeff", "exhaust_discharge_coeff"}
    assert ranges.inlet_discharge_coeff == tuple(derived["inlet_discharge_coeff"]["range"])
    assert ranges.coulomb_friction_n == RandomizationRanges().coulomb_friction_n  # not fitted: the default

    import yaml

    from pneumatic_gym.rl import train
    from pneumatic_gym.rl.training import make_vec_env

    cfg_dir = tmp_path / "configs"
    cfg_dir.mkdir()
    (cfg_dir / "ppo.yml").write_text(
        yaml.safe_dump(
            {
                "ServoPneumatic-v0": {
                    "n_envs": 2,
                    "total_timesteps": 64,
                    "policy": "MlpPolicy",
                    "env_kwargs": {"randomize": True},
                }
            }
        )
    )
    args = train.Args(
        config_dir=str(cfg_dir),
        runs_dir=str(tmp_path / "runs"),
        name="r",
        nominal_params=str(out / "params.json"),
        randomization=str(out / "randomization.json"),
    )
    cfg, _, _ = train.resolve(args)
    kw = cfg["hyperparams"]["env_kwargs"]
    assert kw["nominal_params"] == fitted.to_dict() and kw["randomize"] is True
    assert kw["ranges"] == ranges_to_dict(ranges)
    assert cfg["args"]["randomization"] == str(out / "randomization.json")
    venv = make_vec_env("ServoPneumatic-v0", 2, 0, kw)
    assert venv.get_attr("nominal_params")[0] == fitted
    venv.close()
    with pytest.raises(FileNotFoundError, match=r"env_kwargs.ranges = '.*nope.json': no such file"):
        train.resolve(train.Args(config_dir=str(cfg_dir), runs_dir=str(tmp_path / "runs"), randomization="nope.json"))
    (tmp_path / "bad.json").write_text('{"coulomb_friction_n": [2, 1]}')
    with pytest.raises(ValueError, match=r"env_kwargs.ranges: .*bad.json: .*coulomb_friction_n = \(2, 1\)"):
        train.resolve(
            train.Args(
                config_dir=str(cfg_dir), runs_dir=str(tmp_path / "runs"), randomization=str(tmp_path / "bad.json")
            )
        )
    # a tiny training run records the fitted values in its config.yaml
    (cfg_dir / "ppo.yml").write_text(
        yaml.safe_dump(
            {
                "ServoPneumatic-v0": {
                    "n_envs": 2,
                    "total_timesteps": 64,
                    "policy": "MlpPolicy",
                    "env_kwargs": {"randomize": True},
                    "n_steps": 32,
                    "batch_size": 64,
                    "n_epochs": 1,
                    "policy_kwargs": {"net_arch": [8]},
                }
            }
        )
    )
    train.main(
        [
            "--config-dir",
            str(cfg_dir),
            "--runs-dir",
            str(tmp_path / "runs"),
            "--name",
            "t",
            "--nominal-params",
            str(out / "params.json"),
            "--randomization",
            str(out / "randomization.json"),
            "--eval-freq",
            "0",
            "--checkpoint-freq",
            "0",
            "--no-progress-bar",
        ]
    )
    saved = yaml.safe_load((tmp_path / "runs" / "t" / "config.yaml").read_text())
    assert pg.ActuatorParams.from_dict(saved["hyperparams"]["env_kwargs"]["nominal_params"]) == fitted
    assert saved["hyperparams"]["env_kwargs"]["ranges"] == ranges_to_dict(ranges)
    assert saved["args"]["randomization"] == str(out / "randomization.json")
    # the config key: a JSON path next to the config file
    (cfg_dir / "ppo.yml").write_text(
        yaml.safe_dump(
            {
                "ServoPneumatic-v0": {
                    "n_envs": 2,
                    "total_timesteps": 64,
                    "policy": "MlpPolicy",
                    "env_kwargs": {
                        "nominal_params": "../ident/params.json",
                        "ranges": "../ident/randomization.json",
                    },
                }
            }
        )
    )
    cfg, _, _ = train.resolve(train.Args(config_dir=str(cfg_dir), runs_dir=str(tmp_path / "runs"), name="s"))
    assert cfg["hyperparams"]["env_kwargs"]["nominal_params"] == fitted.to_dict()
    assert cfg["hyperparams"]["env_kwargs"]["ranges"] == ranges_to_dict(ranges)


@pytest.mark.parametrize(("flag", "value"), [("--randomization-k", "0"), ("--randomization-floor", "1.5")])
def test_cli_names_a_bad_randomization_setting_before_fitting(tmp_path, capsys, flag, value):
    log = tmp_path / "rig.csv"
    assert identify_main(["synth", str(log), "--duration-s", "0.2", "--seed", "1"]) == 0
    with pytest.raises(SystemExit):
        identify_main(["fit", str(log), "--out", str(tmp_path / "out"), flag, value])
    assert f"{flag} = {value}" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()  # refused before the fit wrote anything
