"""The per-segment steady-state split: the suite's figure, and the window before a next jump."""

import numpy as np
import pytest

from pneumatic_gym.benchmark.metrics import step_metrics
from studies.ss_by_segment import segment_errors, suite_figure

DT = 1e-3


def _anticipating_trace():
    """Levels 0 -> 1 at 100 (held 300 steps) -> 3 at 400; y jumps with r but leaves 1 at 370."""
    r = np.zeros(800)
    r[100:400], r[400:] = 1.0, 3.0
    y = r.copy()
    y[370:400] = 2.0  # 30 steps early toward the next level
    return {"x_m": y, "ref": r}


def test_the_suite_figure_matches_the_metric_and_counts_the_early_start():
    tr = _anticipating_trace()
    assert suite_figure([tr], "x_m", DT) == pytest.approx(step_metrics(tr["x_m"], tr["ref"], DT)["steady_state_error"])
    # the first hold's window is its last 60 steps, of which 30 sit at error 1: mean 0.5; the last hold is exact
    assert [e for _, e in segment_errors(tr, "x_m", DT)] == pytest.approx([0.5, 0.0])


def test_leaving_out_the_steps_before_a_next_jump_removes_only_the_anticipation():
    tr = _anticipating_trace()
    assert [e for _, e in segment_errors(tr, "x_m", DT, cut_steps=30)] == pytest.approx([0.0, 0.0])
    assert suite_figure([tr], "x_m", DT, cut_steps=30) == 0.0
    last = {"x_m": np.r_[np.zeros(100), np.full(300, 1.2)], "ref": np.r_[np.zeros(100), np.ones(300)]}
    # a hold that ends the episode keeps its whole window
    assert [e for _, e in segment_errors(last, "x_m", DT, cut_steps=30)] == pytest.approx([0.2])
