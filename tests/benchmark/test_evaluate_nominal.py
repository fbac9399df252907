"""evaluate.py --nominal-params: the suite, the baselines and the report on another nominal plant
(e.g. an identified one), with warnings where gains or policies were tuned around another."""

import json
from types import SimpleNamespace

import gymnasium as gym
import pytest
import yaml

from pneumatic_gym import ActuatorParams
from pneumatic_gym.benchmark.suite import build_suite
from pneumatic_gym.commands import evaluate
from pneumatic_gym.envs.randomization import RandomizationRanges, ranges_to_dict
from pneumatic_gym.identify.synth import hidden_params
from pneumatic_gym.rl.loading import POLICY_DIR, load_agent, load_baseline

ENV_ID = "ServoPneumatic-v0"
SMALL = ["--n-per-kind", "1", "--n-random-plants", "0", "--n-steps", "40", "--no-progress-bar"]

pytestmark = pytest.mark.filterwarnings("ignore::pneumatic_gym.physics.friction.PassivityWarning")


def test_the_suite_and_the_baselines_are_built_around_the_given_nominal():
    nom = hidden_params()
    default, fitted = build_suite(ENV_ID, 1, 1), build_suite(ENV_ID, 1, 1, nom)
    assert [s.name for s in fitted] == [s.name for s in default]
    assert all("nominal_params" not in s.episode.env_kwargs for s in default)  # the default suite as it was
    for s in fitted:
        assert ActuatorParams.from_dict(s.episode.env_kwargs["nominal_params"]) == nom
    hard = next(s for s in fitted if s.plant == "hard").episode.options["params"]
    assert hard["coulomb_friction_n"] == pytest.approx(
        nom.coulomb_friction_n * RandomizationRanges().coulomb_friction_n[1]
    )
    env = gym.make(ENV_ID, **fitted[0].episode.env_kwargs)
    assert env.unwrapped.nominal_params == nom
    env.close()
    # the model-based cascade takes the plant's constants from the nominal it is built for
    c_paper = load_baseline("cascade", ENV_ID).agent.c
    c_fit = load_baseline("cascade", ENV_ID, nominal=nom).agent.c
    assert (c_paper != c_fit).any()
    # the cascade under a shipped residual policy stays the one it was trained on (paper preset)
    res = load_agent(str(POLICY_DIR / "ppo_residual_position"), nominal=nom).agent
    assert (res.base.c == c_paper).all()


def test_evaluate_on_an_identified_plant_says_which_and_warns_for_gains_tuned_elsewhere(tmp_path, capsys):
    nom = hidden_params()
    nom.save(tmp_path / "params.json")
    out = tmp_path / "bench"
    evaluate.main(
        [
            "--agents",
            "cascade",
            "--nominal-params",
            str(tmp_path / "params.json"),
            "--out",
            str(out),
            "--no-figures",
        ]
        + SMALL
    )
    summary = json.loads((out / "summary.json").read_text())
    assert summary["nominal_plant"]["source"] == str(tmp_path / "params.json")
    assert ActuatorParams.from_dict(summary["nominal_plant"]["params"]) == nom
    for name in ("pid", "cascade"):
        assert any(n.startswith(f"{name} gains") and "around the paper preset" in n for n in summary["notes"])
    report = (out / "report.md").read_text()
    assert f"Nominal plant: {tmp_path / 'params.json'}: 9 field(s) differ from the paper preset" in report
    scen = json.loads((out / "scenarios.json").read_text())
    assert scen["nominal_plant"]["params"] == nom.to_dict()
    assert all("nominal_params" not in s["env_kwargs"] for s in scen["scenarios"])
    err = capsys.readouterr().err
    assert "warning: cascade gains" in err
    # without --nominal-params: the paper preset, and no plant warning
    evaluate.main(["--agents", "pid", "--out", str(tmp_path / "b2"), "--no-figures"] + SMALL)
    s2 = json.loads((tmp_path / "b2" / "summary.json").read_text())
    assert s2["nominal_plant"]["source"] == "paper" and not any("tuned on plants around" in n for n in s2["notes"])


def test_a_policy_trained_around_another_nominal_or_other_ranges_is_flagged(tmp_path):
    nom = hidden_params()

    def policy(name, env_kwargs):
        cfg = tmp_path / name / "config.yaml"
        cfg.parent.mkdir()
        cfg.write_text(yaml.safe_dump({"hyperparams": {"env_kwargs": env_kwargs}}))
        return SimpleNamespace(name=name, config=cfg)

    ranges = ranges_to_dict(RandomizationRanges(coulomb_friction_n=(0.9, 1.1)))
    pols = [
        policy("on_fit", {"randomize": True, "nominal_params": nom.to_dict()}),
        policy("on_paper", {"randomize": True}),
        policy("own_ranges", {"randomize": True, "nominal_params": nom.to_dict(), "ranges": ranges}),
    ]
    notes = evaluate.plant_notes(ENV_ID, None, [], pols, nom, "fit/params.json")
    assert len(notes) == 2
    assert notes[0].startswith("on_paper was trained on plants around the paper preset, the suite is built around fit")
    assert notes[1].startswith("own_ranges was trained with its own randomization ranges")
    assert evaluate.plant_notes(ENV_ID, None, [], pols[1:2], ActuatorParams.paper(), "paper") == []


def test_bad_nominal_params_get_clear_errors(tmp_path):
    with pytest.raises(SystemExit, match=r"--nominal-params '.*nope.json': no such file"):
        evaluate.main(["--agents", "pid", "--nominal-params", str(tmp_path / "nope.json")] + SMALL)
    (tmp_path / "bad.json").write_text('{"coulomb_friction": 1.0}')
    with pytest.raises(SystemExit, match=r"bad.json'.*unknown ActuatorParams field\(s\): \['coulomb_friction'\]"):
        evaluate.main(["--agents", "pid", "--nominal-params", str(tmp_path / "bad.json")] + SMALL)
    (tmp_path / "neg.json").write_text('{"preset": "paper", "load_mass_kg": -1.0}')  # a partial file names its preset
    with pytest.raises(SystemExit, match=r"neg.json'.*load_mass_kg"):
        evaluate.main(["--agents", "pid", "--nominal-params", str(tmp_path / "neg.json")] + SMALL)
    with pytest.raises(SystemExit):
        evaluate.main(["--nominal-params", "x.json", "--grid", "load_mass_kg=0:1:2"])
