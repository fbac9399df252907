"""The per-seed table groups <config>_s<seed> policies and reports mean +- std over seeds."""

import json

from studies.seed_table import table


def test_seed_table_mean_and_std(tmp_path):
    def agg(rmse, kind="policy"):
        return {
            "kind": kind,
            "rmse": rmse,
            "itae": 2 * rmse,
            "steady_state_error": 1e-4,
            "action_smoothness": 0.05,
            "air_consumption_kg": 1e-4,
            "normalized_to_strongest": {"rmse": rmse / 0.01, "itae": None},
        }

    summary = {
        "env_id": "ServoPneumatic-v0",
        "strongest_baseline": "cascade",
        "agents": {
            "pid": agg(0.02, "baseline"),
            "cascade": agg(0.01, "baseline"),
            "ppo_s1": agg(0.004),
            "ppo_s2": agg(0.006),
            "ppo_s3": agg(0.008),
        },
    }
    out = table(summary)
    assert "pid" not in out and "cascade |" not in out.split("\n")[2]
    rows = [r for r in out.splitlines() if r.startswith("| ppo |")]
    assert [r.split("|")[2].strip() for r in rows] == ["1", "2", "3"]
    mean_row = [r for r in out.splitlines() if "mean ± std (3)" in r][0]
    assert "6 ± 2" in mean_row  # RMSE [mm]: 4, 6, 8 -> 6 +- 2 (sample std)
    assert "–" in rows[0]  # an undefined ratio stays undefined
    json.dumps(summary)
