"""Episode lists of the training distribution: the reference kinds in turn, one per seed."""

from pneumatic_gym.benchmark.rollout import kinds_in_turn
from pneumatic_gym.envs.references import KINDS


def test_kinds_in_turn_cycles_every_kind_and_keeps_each_seed():
    n = 2 * len(KINDS) + 1
    eps = kinds_in_turn(range(40, 40 + n), {"randomize": True}, params={"load_mass_kg": 1.0})
    assert [e.seed for e in eps] == list(range(40, 40 + n))
    assert [e.options["reference"]["kind"] for e in eps] == [*KINDS, *KINDS, KINDS[0]]
    assert all(e.options["params"] == {"load_mass_kg": 1.0} and e.env_kwargs == {"randomize": True} for e in eps)
    eps[0].env_kwargs["randomize"] = False  # each episode owns its kwargs
    assert eps[1].env_kwargs == {"randomize": True}
