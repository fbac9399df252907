"""No silent faults: simulate() reports an integration fault, and every edge of every
documented parameter range (one field at a time, and pairs at random, from the ``paper``
preset) either simulates the paper's runs cleanly or is refused with a ValueError."""

import math
import warnings

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pneumatic_gym import PARAMETER_TABLE, ActuatorParams, SimulationFault, SimulationFaultWarning, simulate
from pneumatic_gym.paper_runs import paper_scenarios

PAPER = ActuatorParams.paper()
RUNS = paper_scenarios()


def edges(name):
    """The two edges of a field's range; an open lower bound is approached to 1e-6 of the preset value."""
    s = PARAMETER_TABLE[name]
    lo = s.lo + max(abs(getattr(PAPER, name)) * 1e-6, 1e-12) if s.lo_open else s.lo
    hi = s.hi if math.isfinite(s.hi) else 1e6 * abs(getattr(PAPER, name))
    return lo, hi


def simulates_cleanly_or_is_refused(changes, keys=tuple(RUNS)):
    try:
        params = PAPER.replace(**changes)
    except ValueError:
        return  # a cross-field rule refuses the combination: an error, not a silent fault
    for key in keys:
        kw = {**RUNS[key], "params": params}
        try:
            simulate(**kw, on_fault="raise")
        except SimulationFault as exc:
            pytest.fail(f"{changes} faults in run {key}: {exc}")
        except ValueError:
            return  # e.g. the run's start position lies outside a tiny stroke: refused, not silent


def test_a_fault_warns_with_code_and_time_or_raises():
    nan_run = {**RUNS["a"], "params": PAPER, "duration_s": 0.01}
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert simulate(**nan_run).fault == 0.0  # healthy runs stay silent
    # a current that turns NaN at t = 5 ms makes the state non-finite in the step that ends at 5.1 ms
    bad = {**nan_run, "currents_a": lambda t: (math.nan, 0.0) if t > 0.0049 else (0.0, 0.0)}
    with pytest.warns(SimulationFaultWarning, match=r"fault 1 \(non-finite state\).* t = 0.0051 s") as rec:
        tr = simulate(**bad)
    assert tr.fault == rec[0].message.code == 1.0 and rec[0].message.time_s == pytest.approx(0.0051)
    with pytest.raises(SimulationFault) as exc:
        simulate(**bad, on_fault="raise")
    assert exc.value.code == tr.fault
    with pytest.raises(ValueError, match="on_fault"):
        simulate(**nan_run, on_fault="sometimes")


@pytest.mark.parametrize("name", list(PARAMETER_TABLE))
def test_every_range_edge_simulates_cleanly_or_is_refused(name):
    for v in edges(name):
        simulates_cleanly_or_is_refused({name: v})


def test_the_edges_reported_in_issue_11_are_excluded_or_clean():
    for changes in ({"laminar_pressure_ratio": 1.0}, {"coulomb_friction_n": 1e-6}, {"dead_volume_2_m3": 1e-12}):
        with pytest.raises(ValueError, match="out of range"):
            PAPER.replace(**changes)
    simulates_cleanly_or_is_refused({"spool_spring_n_per_m": 1e8})


NAMES = sorted(PARAMETER_TABLE)


@settings(max_examples=15, deadline=None, derandomize=True)
@given(st.sampled_from(NAMES), st.sampled_from(NAMES), st.booleans(), st.booleans())
def test_pairs_of_range_edges(a, b, a_hi, b_hi):
    simulates_cleanly_or_is_refused({a: edges(a)[a_hi], b: edges(b)[b_hi]}, keys=("a", "c", "j", "l"))
