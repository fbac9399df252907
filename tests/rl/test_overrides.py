"""--set and --seeds parsing (pneumatic_gym/rl/overrides.py)."""

import pytest

from pneumatic_gym.rl import overrides as O


def test_values_and_splitting():
    assert O.parse_value("1e-4") == 1e-4 and isinstance(O.parse_value("64"), int)
    assert O.parse_value("true") is True and O.parse_value("[64, 64]") == [64, 64] and O.parse_value("tanh") == "tanh"
    assert O.split_top("1,[2,3],{a: 1, b: 2}") == ["1", "[2,3]", "{a: 1, b: 2}"]


def test_grid_is_the_cartesian_product_in_order():
    g = O.grid(["learning_rate=1e-4,3e-4", "policy_kwargs.net_arch=[8,8],[16,16]"])
    assert g == [
        {"learning_rate": "1e-4", "policy_kwargs.net_arch": "[8,8]"},
        {"learning_rate": "1e-4", "policy_kwargs.net_arch": "[16,16]"},
        {"learning_rate": "3e-4", "policy_kwargs.net_arch": "[8,8]"},
        {"learning_rate": "3e-4", "policy_kwargs.net_arch": "[16,16]"},
    ]
    assert O.grid([]) == [{}]


def test_apply_reaches_into_mappings_and_copies():
    hp = {"learning_rate": 1e-3, "env_kwargs": {"randomize": True}}
    out = O.apply(hp, {"learning_rate": "3e-4", "env_kwargs.air_weight": "0.1", "residual.scale": "0.2"})
    assert out == {
        "learning_rate": 3e-4,
        "env_kwargs": {"randomize": True, "air_weight": 0.1},
        "residual": {"scale": 0.2},
    }
    assert hp == {"learning_rate": 1e-3, "env_kwargs": {"randomize": True}}
    with pytest.raises(ValueError, match="not a mapping"):
        O.apply(hp, {"learning_rate.x": "1"})


@pytest.mark.parametrize("items, needle", [(["lr"], "key=value"), (["a=1", "a=2"], "twice"), (["a=1,,2"], "empty")])
def test_bad_set_items(items, needle):
    with pytest.raises(ValueError, match=needle):
        O.parse_set(items)


def test_single_values_and_seeds():
    assert O.single_values(["a=1"]) == {"a": "1"}
    with pytest.raises(ValueError, match="a sweep"):
        O.single_values(["a=1,2"])
    assert O.parse_seeds("0, 1,7") == [0, 1, 7]
    for bad in ("", "a", "-1"):
        with pytest.raises(ValueError, match="--seeds"):
            O.parse_seeds(bad)
