"""pneumatic-gym frontier: the oracle's per-scenario rows, the reach bound's, and a resumable run."""

import json

import pytest

from pneumatic_gym.benchmark.frontier import load_frontier
from pneumatic_gym.commands import frontier

TINY = ["--samples", "4", "--horizon-steps", "5", "--knot-steps", "5", "--workers", "1", "--n-steps", "20"]


def test_a_tiny_run_writes_rows_the_bound_and_its_provenance(tmp_path):
    out = tmp_path / "f.json"
    rec = frontier.main([*TINY, "--scenarios", "step-0/nominal,sine-1/hard", "--out", str(out)])
    stored = json.loads(out.read_text())
    assert [r["scenario"] for r in stored["rows"]] == ["step-0/nominal", "sine-1/hard"]
    assert all(r["steps"] == 20 for r in stored["rows"])
    assert [r["scenario"] for r in stored["reach_bound_rows"]] == ["step-0/nominal", "sine-1/hard"]
    # the bound is a lower bound on the oracle, scenario by scenario
    for o, b in zip(stored["rows"], stored["reach_bound_rows"]):
        assert b["rmse"] <= o["rmse"] + 1e-12
    assert stored["command"].startswith("pneumatic-gym frontier ")
    assert stored["settings"]["samples"] == 4 and rec["n_steps"] == 20
    assert not (tmp_path / "f.json.partial.json").exists()
    # a subset is not the suite: evaluate would not show it
    rec2, why = load_frontier("ServoPneumatic-v0", ["step-0/nominal"], 20, folder=tmp_path)
    assert rec2 is None and why


def test_an_interrupted_run_must_be_resumed_or_removed(tmp_path):
    out = tmp_path / "f.json"
    (tmp_path / "f.json.partial.json").write_text(json.dumps({"settings": {}, "n_steps": 20, "done": {}}))
    with pytest.raises(SystemExit, match="--resume"):
        frontier.main([*TINY, "--scenarios", "step-0/nominal", "--out", str(out)])
    with pytest.raises(SystemExit, match="other settings"):
        frontier.main([*TINY, "--scenarios", "step-0/nominal", "--out", str(out), "--resume"])


def test_unknown_scenarios_are_named():
    with pytest.raises(SystemExit, match="nope"):
        frontier.main([*TINY, "--scenarios", "nope"])


def test_merge_takes_each_scenarios_best_run_and_records_every_run(tmp_path):
    from pneumatic_gym.benchmark.suite import build_suite

    suite = build_suite("ServoPneumatic-v0")[:3]
    names = [s.name for s in suite]
    base = {"env_id": "ServoPneumatic-v0", "suite": "v1", "suite_version": 1, "n_steps": 5, "agent": "oracle"}
    meta = {"simulator_fingerprint": "x", "created": "t", "machine": "m", "workers": 1, "wall_seconds": 2.0}

    def row(n, rmse):
        return {"scenario": n, "kind": "k", "plant": "p", "rmse": rmse, "itae": rmse}

    a = {**base, **meta, "label": "A", "settings": {}, "command": "pneumatic-gym frontier --out /x/a.json"}
    a |= {"cpu_seconds": 3.0, "rows": [row(n, r) for n, r in zip(names, (1.0, 2.0, 3.0))]}
    b = {**base, **meta, "label": "B", "settings": {}, "command": "pneumatic-gym frontier --out /y/b.json"}
    b |= {"cpu_seconds": 4.0, "rows": [row(names[1], 1.5), row(names[2], 3.5)]}
    pa, pb = tmp_path / "a.json", tmp_path / "b.json"
    pa.write_text(json.dumps(a))
    pb.write_text(json.dumps(b))
    rec = frontier.merge_runs([pa, pb], suite)
    assert [r["rmse"] for r in rec["rows"]] == [1.0, 1.5, 3.0]
    assert [r["oracle_run"] for r in rec["rows"]] == [0, 1, 0]
    assert rec["cpu_seconds"] == 7.0 and len(rec["runs"]) == 2
    assert "/x/" not in rec["command"] and "--merge a.json,b.json" in rec["command"]
    with pytest.raises(SystemExit, match="no run covers"):
        frontier.merge_runs([pb], suite)


@pytest.mark.parametrize("suite", ["rig", "rig2"])
def test_each_rig_suite_gets_its_own_frontier_file(suite, tmp_path, monkeypatch):
    from pneumatic_gym.benchmark import frontier as F
    from pneumatic_gym.benchmark.rig_suite import RIG_SUITES

    monkeypatch.setattr(F, "FRONTIER_DIR", tmp_path)
    rec = frontier.main([*TINY, "--n-steps", "10", "--suite", suite, "--scenarios", "step-1/hard"])
    path = tmp_path / f"ServoPneumatic-v0-{suite}.json"
    stored = json.loads(path.read_text())
    assert stored["suite"] == suite and stored["suite_version"] == RIG_SUITES[suite].version == rec["suite_version"]
    assert [r["scenario"] for r in stored["rows"]] == ["step-1/hard"]


def test_a_run_with_bang_candidates_resumes(tmp_path):
    """The partial file stores the settings as JSON (bang_steps a list): resuming compares them so."""
    args = [*TINY, "--samples", "8", "--bang-steps", "2", "--scenarios", "step-0/nominal,step-1/nominal"]
    out = tmp_path / "f.json"
    full = frontier.main([*args, "--out", str(out)])
    partial = {"scenarios": ["step-0/nominal", "step-1/nominal"], "settings": full["settings"], "n_steps": 20}
    partial["done"] = {"0": {"row": full["rows"][0], "wall_s": 1.0}}
    (tmp_path / "g.json.partial.json").write_text(json.dumps(partial))
    resumed = frontier.main([*args, "--out", str(tmp_path / "g.json"), "--resume"])
    assert resumed["rows"][0] == json.loads(json.dumps(full["rows"][0]))
    assert [r["scenario"] for r in resumed["rows"]] == ["step-0/nominal", "step-1/nominal"]


def test_the_merge_command_names_a_force_or_rig_suite(tmp_path):
    """The stored command reproduces the merge: --env-id / --suite where they are not the defaults."""
    from pneumatic_gym.benchmark.suite import build_suite

    suite = build_suite("ServoPneumaticForce-v0")[:1]
    rec = {"env_id": "ServoPneumaticForce-v0", "suite": "v1", "suite_version": 1, "n_steps": 5, "agent": "oracle"}
    rec |= {"simulator_fingerprint": "x", "created": "t", "machine": "m", "workers": 1, "wall_seconds": 1.0}
    rec |= {"cpu_seconds": 1.0, "label": "A", "settings": {}, "command": "pneumatic-gym frontier --out a.json"}
    rec |= {"rows": [{"scenario": suite[0].name, "kind": "k", "plant": "p", "rmse": 1.0, "itae": 1.0}]}
    (tmp_path / "a.json").write_text(json.dumps(rec))
    merged = frontier.merge_runs([tmp_path / "a.json"], suite)
    assert merged["command"].endswith("pneumatic-gym frontier --env-id ServoPneumaticForce-v0 --merge a.json")
