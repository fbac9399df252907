"""Regression guard on the paper reproduction (docs/paper.md): the pass count, which figures
miss their band, and the key simulated figures of the calibrated preset. A change that moves
any of them must update the docs page, and say why."""

import math

import pytest

import pneumatic_gym as pg
from pneumatic_gym.paper import figures as F
from pneumatic_gym.paper.reproduce import table_markdown
from tools.doctables import DOCS, block

MISSED = {"dead_a", "dead_c", "dead_d", "drop_frac_a", "drop_frac_c", "stop_e", "stop_f"}
"""The figures the preset cannot meet together with the others (docs/paper.md, Calibration)."""


@pytest.fixture(scope="module")
def rows():
    params = pg.ActuatorParams.paper()
    return F.evaluate(F.run_paper(params), 0.5 * params.stroke_m)


def test_twenty_of_twenty_seven_figures_in_band(rows):
    assert len(rows) == 27
    assert sum(r["passed"] for r in rows) == 20
    assert {r["key"] for r in rows if not r["passed"]} == MISSED


@pytest.mark.parametrize(
    "key, value",
    [
        ("speed_a", 2.5657),
        ("speed_b", 1.4646),
        ("speed_c", -2.4894),
        ("speed_d", -1.3776),  # m/s
        ("p2_peak_h", 5.4669e6),  # Pa: the 250 N hit, paper "almost 6 MPa"
        ("amp_ratio", 1.9942),
    ],
)
def test_key_figures(rows, key, value):
    r = next(r for r in rows if r["key"] == key)
    assert r["passed"] and r["lo"] <= r["simulated"] <= r["hi"]
    assert r["simulated"] == pytest.approx(value, rel=1e-4)


def test_peak_speeds_obey_the_physics(rows):
    """Loaded runs are slower than unloaded ones, retracting (smaller annulus) slower than extending."""
    v = {r["key"]: r["simulated"] for r in rows}
    assert v["speed_a"] > v["speed_b"] > 0 > v["speed_d"] > v["speed_c"]
    assert abs(v["speed_c"]) < v["speed_a"] and math.isfinite(v["p2_peak_h"])


def test_docs_table_is_the_simulated_one(rows):
    page = (DOCS / "paper.md").read_text()
    assert block(page, "paper-table") == table_markdown(rows).rstrip("\n"), (
        "paste the output of python -m pneumatic_gym.paper into docs/paper.md"
    )
