"""``evaluate.py --suite rig``: the rig suite's tables, the sim-to-real table (rig / v1), and a
summary that names the suite; bad combinations refused before any work."""

from __future__ import annotations

import json

import pytest

from pneumatic_gym.benchmark.rig_suite import RIG_SUITE_VERSION
from pneumatic_gym.commands import evaluate


@pytest.mark.parametrize("suite, version", [("rig", RIG_SUITE_VERSION), ("rig2", 2)])
def test_rig_suite_run_writes_the_sim_to_real_gap(suite, version, tmp_path, capsys):
    out = tmp_path / "rig"
    evaluate.main(
        ["--suite", suite, "--n-steps", "50", "--agents", "pid", "--no-figures", "--no-progress-bar", "--out", str(out)]
    )
    printed = capsys.readouterr().out
    assert "Rig-physics benchmark" in printed and "Sim-to-real gap" in printed and "### Per plant group" in printed
    assert f"rig suite v{version}" in printed
    summary = json.loads((out / "summary.json").read_text())
    assert summary["suite"] == suite and summary["suite_version"] == version
    assert summary["nominal_plant"]["source"] == suite and summary["n_scenarios"] == 60
    gap = summary["sim_to_real"]["pid"]
    assert gap["rmse_rig"] > 0 and gap["rmse_v1"] > 0
    assert gap["rmse_ratio"] == pytest.approx(gap["rmse_rig"] / gap["rmse_v1"])
    v1 = summary["suite_v1"]  # the same run's suite-v1 aggregate, every metric
    assert v1["aggregate"]["pid"]["rmse"] == pytest.approx(gap["rmse_v1"]) and "settled_ss_error" in str(v1)
    assert "Sim-to-real gap" in (out / "report.md").read_text()
    scenarios = json.loads((out / "scenarios.json").read_text())["scenarios"]
    assert all(s["params"]["valve_flow_model"] == 1.0 for s in scenarios)
    stops = {s["params"]["stop_stiffness_n_per_m"] > 0 for s in scenarios}
    assert stops == {suite == "rig2"}  # rig v1: rigid stops; rig v2: a bumper on every plant


@pytest.mark.parametrize(
    "extra, match",
    [(["--suite", "v2"], "valid v1, rig, rig2"), (["--suite", "rig", "--grid", "load_mass_kg=0:1:2"], "rig preset")],
)
def test_bad_suite_arguments_are_refused(extra, match, tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        evaluate.main([*extra, "--agents", "pid", "--out", str(tmp_path / "x")])
    assert exc.value.code != 0 and match in capsys.readouterr().err


def test_the_rig_suite_shows_its_own_stored_oracle(tmp_path, monkeypatch, capsys):
    """The rig suite reads frontiers/<env>-rig.json (never suite v1's): an oracle stored at half
    the PID's rig RMSE gives the PID a ratio of 2 to it; a stored one of another rig-suite
    version is refused with a note."""
    from pneumatic_gym.benchmark import frontier as F
    from pneumatic_gym.benchmark.report import dump_json

    monkeypatch.setattr(F, "FRONTIER_DIR", tmp_path)
    small = ["--suite", "rig", "--n-steps", "20", "--agents", "pid", "--no-figures", "--no-progress-bar"]
    plain = evaluate.main([*small, "--out", str(tmp_path / "a")])
    assert "oracle" not in plain["aggregate"] and "no stored oracle frontier" in capsys.readouterr().err
    rows = [{**r, "rmse": 0.5 * r["rmse"]} for r in plain["rows"]["pid"]]
    rec = {"env_id": "ServoPneumatic-v0", "suite": "rig", "suite_version": RIG_SUITE_VERSION, "n_steps": 20}
    rec |= {"label": "test oracle", "command": "pneumatic-gym frontier --suite rig (test)", "machine": "test"}
    rec |= {"workers": 1, "wall_seconds": 1.0, "cpu_seconds": 1.0, "rows": rows, "reach_bound_rows": None}
    path = F.frontier_path("ServoPneumatic-v0", "rig", tmp_path)
    path.write_text(dump_json(rec))
    res = evaluate.main([*small, "--out", str(tmp_path / "b")])
    assert res["aggregate"]["pid"]["normalized_to_oracle"]["rmse"] == pytest.approx(2.0, rel=1e-12)
    assert res["rows"]["pid"] == plain["rows"]["pid"]
    assert json.loads((tmp_path / "b" / "summary.json").read_text())["frontier"]["source"].endswith("-rig.json")
    path.write_text(dump_json({**rec, "suite_version": RIG_SUITE_VERSION + 1}))
    res = evaluate.main([*small, "--out", str(tmp_path / "c")])
    assert "oracle" not in res["aggregate"] and f"v{RIG_SUITE_VERSION + 1}" in capsys.readouterr().err
