"""The benchmark report: registry-driven agent list, strongest baseline, per-group tables,
undefined ratios as null/–/empty, outside SB3 zips, per-controller trace figures."""

import csv
import json
import math

import numpy as np
import pytest
import yaml

from pneumatic_gym.benchmark.metrics import LOWER_IS_BETTER
from pneumatic_gym.benchmark.report import dump_json
from pneumatic_gym.benchmark.scoring import PLANT_GROUPS, strongest_baseline, summarize
from pneumatic_gym.commands import evaluate
from pneumatic_gym.control import baselines
from pneumatic_gym.envs.references import KINDS
from pneumatic_gym.provenance import FINGERPRINT_KEY

SMALL = ["--n-per-kind", "1", "--n-random-plants", "0", "--n-steps", "60", "--no-progress-bar"]
ENV_ID = "ServoPneumatic-v0"


def strict_json(path):
    """Parse refusing NaN / Infinity (Python's json accepts them by default)."""

    def bad(name):
        raise ValueError(f"{path}: non-standard JSON constant {name}")

    return json.loads(path.read_text(), parse_constant=bad)


def _row(scenario, kind, plant, **m):
    base = dict.fromkeys(LOWER_IS_BETTER, 1.0)  # every metric the report aggregates
    return {**base, **m, "scenario": scenario, "kind": kind, "plant": plant, "fault": False, "steps": 10}


def test_strongest_is_the_baseline_with_the_lowest_mean_itae_and_undefined_ratios_are_nan():
    # "other" has the worse RMSE but the lower ITAE: ITAE decides; the policy never counts
    sc = [
        ("step-0/nominal", "step", "nominal"),
        ("sine-0/rand-0", "sine", "rand-0"),
        ("sine-0/rand-1", "sine", "rand-1"),
    ]
    rows = {
        "pid": [_row(*s, itae=2.0, rmse=1.0, overshoot_pct=0.0) for s in sc],
        "other": [_row(*s, itae=1.0, rmse=3.0, overshoot_pct=0.0) for s in sc],
        "rl": [_row(*s, itae=0.1, rmse=0.5, overshoot_pct=math.nan) for s in sc],
    }
    kinds = {"pid": "baseline", "other": "baseline", "rl": "policy"}
    agg, best = summarize(rows, kinds, {n: n for n in rows})
    assert best == "other" == strongest_baseline(agg, ["pid", "other"])
    assert agg["rl"]["normalized_to_pid"]["itae"] == pytest.approx(0.05)
    assert agg["rl"]["normalized_to_strongest"]["itae"] == pytest.approx(0.1)
    assert math.isnan(agg["pid"]["normalized_to_pid"]["overshoot_pct"])  # 0/0
    assert list(agg["rl"]["per_plant"]) == ["nominal", "random"]  # rand-* merged, absent groups left out
    assert agg["rl"]["per_plant"]["random"]["n_scenarios"] == 2
    assert list(agg["rl"]["per_kind"]) == ["step", "sine"]
    text = dump_json(agg)
    assert "NaN" not in text and json.loads(text)["pid"]["normalized_to_pid"]["overshoot_pct"] is None
    with pytest.raises(ValueError):
        json.dumps({"x": math.nan}, allow_nan=False)  # what dump_json relies on


@pytest.fixture
def gains_dir(tmp_path, monkeypatch):
    """A gains folder with the PID's and a second, registered baseline ("softpid": the PID
    with half its gains) whose gains carry a stale simulator fingerprint."""
    d = tmp_path / "gains"
    d.mkdir()
    pid = json.loads(baselines.get("pid").gains_path().read_text())
    (d / "pid.json").write_text(json.dumps(pid))
    soft = {
        ENV_ID: {
            **pid[ENV_ID],
            FINGERPRINT_KEY: "0000000000000000",
            "gains": {
                **pid[ENV_ID]["gains"],
                "kp": pid[ENV_ID]["gains"]["kp"] / 2,
                "ki": pid[ENV_ID]["gains"]["ki"] / 2,
            },
        }
    }
    (d / "softpid.json").write_text(json.dumps(soft))
    monkeypatch.setitem(
        baselines.BASELINES,
        "softpid",
        baselines.Baseline("softpid", "pneumatic_gym.control.pid", "PIDGains", "the PID at half gain (test)"),
    )
    return d


def test_default_agents_come_from_the_registry(tmp_path, gains_dir, capsys):
    from pneumatic_gym.rl.loading import shipped_policies

    out = tmp_path / "bench"
    evaluate.main(["--gains-dir", str(gains_dir), "--out", str(out), "--no-figures", *SMALL])
    s = strict_json(out / "summary.json")
    shipped = {  # every shipped policy of the position task, read from its own config
        p.name
        for p in shipped_policies()
        if yaml.safe_load((p / "config.yaml").read_text())["args"]["env_id"] == "ServoPneumatic-v0"
    }
    assert list(s["agents"])[:2] == ["pid", "softpid"] and set(s["agents"]) == {"pid", "softpid"} | shipped
    assert {n: a["kind"] for n, a in s["agents"].items()} == {
        "pid": "baseline",
        "softpid": "baseline",
        **{n: "policy" for n in shipped},
    }
    assert s["agents"]["softpid"]["label"] == "the PID at half gain (test)"
    itae = {n: s["agents"][n]["itae"] for n in ("pid", "softpid")}
    assert s["strongest_baseline"] == min(itae, key=itae.get)
    assert any("softpid gains" in n and "0000000000000000" in n for n in s["notes"])  # stale fingerprint
    for a in s["agents"].values():
        assert set(a["per_plant"]) == {"nominal", "hard", "light"}  # no random plant in this suite
        assert set(a["per_kind"]) == set(KINDS)
        for g in list(a["per_plant"].values()) + list(a["per_kind"].values()):
            assert {
                "rmse",
                "itae",
                "steady_state_error",
                "air_consumption_kg",
                "normalized_to_pid",
                "normalized_to_strongest",
            } <= set(g)
        assert set(a["normalized_to_strongest"]) == set(a["normalized_to_pid"])
    text = capsys.readouterr().out
    assert f"Strongest classical baseline (lowest mean ITAE): **{s['strongest_baseline']}**" in text
    assert "### Per plant group" in text and "### Per reference kind" in text and "### Per scenario" not in text
    report = (out / "report.md").read_text()
    assert "### Per scenario" in report and "| softpid |" in report


def test_agents_list_takes_baseline_names_and_the_pid_always_runs_first(tmp_path, gains_dir):
    out = tmp_path / "bench"
    evaluate.main(["--agents", "softpid", "--gains-dir", str(gains_dir), "--out", str(out), "--no-figures", *SMALL])
    assert list(strict_json(out / "summary.json")["agents"]) == ["pid", "softpid"]
    with pytest.raises(SystemExit, match="cascade.json"):  # registered but not tuned in this folder
        evaluate.main(["--agents", "cascade", "--gains-dir", str(gains_dir), "--out", str(tmp_path / "bench2"), *SMALL])


def test_undefined_ratios_are_null_dash_and_empty(tmp_path, gains_dir):
    # 300 steps: the step references have not stepped yet, so step metrics are undefined and
    # the air of a resting rod is 0 / 0
    out = tmp_path / "bench"
    evaluate.main(
        [
            "--agents",
            "softpid",
            "--gains-dir",
            str(gains_dir),
            "--out",
            str(out),
            "--n-per-kind",
            "1",
            "--n-random-plants",
            "0",
            "--n-steps",
            "300",
            "--no-figures",
            "--no-progress-bar",
        ]
    )
    s = strict_json(out / "summary.json")
    strict_json(out / "scenarios.json")
    soft = s["agents"]["softpid"]
    assert soft["overshoot_pct"] is None and soft["normalized_to_pid"]["overshoot_pct"] is None
    assert soft["normalized_to_strongest"]["overshoot_pct"] is None
    assert soft["per_kind"]["step"]["normalized_to_pid"]["steady_state_error"] is None
    report = (out / "report.md").read_text()
    assert "–" in report and "nan" not in report.lower() and "inf" not in report.lower()
    with (out / "scenarios.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    cells = [v for r in rows for v in r.values()]
    assert not any(v.lower() in ("nan", "inf", "-inf") for v in cells)
    step = next(r for r in rows if r["agent"] == "softpid" and r["scenario"] == "step-0/nominal")
    assert step["overshoot_pct_over_pid"] == "" and step["overshoot_pct"] == ""
    for r in rows:  # every ratio is empty or an ordinary number
        for k, v in r.items():
            if "_over_" in k and v:
                assert np.isfinite(float(v)) and float(v) < 1e12, (k, v)


@pytest.fixture(scope="module")
def outside_model(tmp_path_factory):
    """A tiny SB3 PPO model and its VecNormalize pickle, saved without train.py (no config.yaml)."""
    import gymnasium as gym
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    d = tmp_path_factory.mktemp("outside")
    venv = VecNormalize(DummyVecEnv([lambda: gym.make(ENV_ID)]), norm_reward=False)
    model = PPO(
        "MlpPolicy", venv, n_steps=64, batch_size=64, n_epochs=1, seed=0, device="cpu", policy_kwargs={"net_arch": [8]}
    )
    model.learn(64)
    model.save(d / "policy.zip")
    venv.save(str(d / "vecnormalize.pkl"))
    venv.close()
    return d


def test_outside_zip_with_and_without_vecnormalize(tmp_path, outside_model):
    zip_path = outside_model / "policy.zip"
    with pytest.raises(SystemExit, match="--env-id"):
        evaluate.main(["--agents", str(zip_path), "--out", str(tmp_path / "x"), *SMALL])
    out = tmp_path / "raw"
    evaluate.main(["--agents", str(zip_path), "--env-id", ENV_ID, "--out", str(out), "--no-figures", *SMALL])
    s = strict_json(out / "summary.json")
    name = f"{outside_model.name}:policy"
    assert list(s["agents"]) == ["pid", name] and s["agents"][name]["kind"] == "policy"
    assert any("raw observations" in n for n in s["notes"]) and any("fingerprint is unknown" in n for n in s["notes"])
    out = tmp_path / "norm"
    evaluate.main(
        [
            "--agents",
            str(zip_path),
            "--env-id",
            ENV_ID,
            "--vecnormalize",
            str(outside_model / "vecnormalize.pkl"),
            "--out",
            str(out),
            *SMALL,
        ]
    )
    s = strict_json(out / "summary.json")
    assert "vecnormalize.pkl" in s["agents"][name]["label"]
    assert not any("raw observations" in n for n in s["notes"])
    # figures on: each controller alone on a step and a sine of the hard plant
    for agent in ("pid", f"{outside_model.name}-policy"):
        for sc in ("step-0_hard", "sine-0_hard"):
            assert (out / f"trace_{agent}_{sc}.png").exists(), (agent, sc)
    assert (out / "comparison.png").exists()


def test_outside_zip_errors_name_the_file(tmp_path, outside_model):
    bad_zip = tmp_path / "broken.zip"
    bad_zip.write_bytes((outside_model / "policy.zip").read_bytes()[:500])
    bad_pkl = tmp_path / "broken.pkl"
    bad_pkl.write_bytes(b"not a pickle")
    base = ["--env-id", ENV_ID, "--out", str(tmp_path / "o"), *SMALL]
    with pytest.raises(SystemExit, match="broken.zip"):
        evaluate.main(["--agents", str(bad_zip), *base])
    with pytest.raises(SystemExit, match="broken.pkl"):
        evaluate.main(["--agents", str(outside_model / "policy.zip"), "--vecnormalize", str(bad_pkl), *base])
    with pytest.raises(SystemExit, match="missing.pkl"):
        evaluate.main(
            ["--agents", str(outside_model / "policy.zip"), "--vecnormalize", str(tmp_path / "missing.pkl"), *base]
        )
    with pytest.raises(SystemExit, match="--vecnormalize"):  # no .zip to apply it to
        evaluate.main(["--agents", "pid", "--vecnormalize", str(outside_model / "vecnormalize.pkl"), *base])


def test_plant_groups_cover_the_suite():
    from pneumatic_gym.benchmark.scoring import plant_group

    assert [plant_group(p) for p in ("nominal", "hard", "light", "rand-0", "rand-7")] == [
        "nominal",
        "hard",
        "light",
        "random",
        "random",
    ]
    assert set(PLANT_GROUPS) == {"nominal", "hard", "light", "random"}
