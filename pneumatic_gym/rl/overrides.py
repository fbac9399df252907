"""``--set key=value[,value...]`` overrides of a config section, their grids, and ``--seeds``.

A key is a config field (``learning_rate``) or a dotted path into a mapping
(``env_kwargs.air_weight``, ``residual.scale``); a value is read as an int, a float
(``1e-4`` included, which YAML 1.1 would leave a string) or YAML (``true``, ``[64, 64]``).
Several comma-separated values (commas inside brackets do not split) make a sweep: the
grid is the Cartesian product over the keys.
"""

from __future__ import annotations

import copy
import itertools
from typing import Any

import yaml


def parse_value(s: str) -> Any:
    s = s.strip()
    for conv in (int, float):
        try:
            return conv(s)
        except ValueError:
            pass
    try:
        return yaml.safe_load(s)
    except yaml.YAMLError as exc:
        raise ValueError(f"--set value {s!r}: not a number or YAML ({exc})") from None


def split_top(s: str, sep: str = ",") -> list[str]:
    """``s`` split at ``sep`` outside brackets and braces."""
    out, depth, cur = [], 0, ""
    for ch in s:
        depth += ch in "[{("
        depth -= ch in "]})"
        if ch == sep and depth == 0:
            out.append(cur)
            cur = ""
        else:
            cur += ch
    return out + [cur]


def parse_set(items: tuple[str, ...] | list[str]) -> dict[str, list[str]]:
    """``{key: [raw value, ...]}`` from ``--set`` items, in the given order."""
    out: dict[str, list[str]] = {}
    for item in items:
        key, eq, vals = item.partition("=")
        key = key.strip()
        if not eq or not key or not vals.strip():
            raise ValueError(f"--set {item!r}: expected key=value[,value...], e.g. learning_rate=1e-4,3e-4")
        if key in out:
            raise ValueError(f"--set {key} given twice")
        raw = [v.strip() for v in split_top(vals)]
        if any(not v for v in raw):
            raise ValueError(f"--set {item!r}: empty value")
        for v in raw:
            parse_value(v)
        out[key] = raw
    return out


def grid(items: tuple[str, ...] | list[str]) -> list[dict[str, str]]:
    """Every combination of the ``--set`` values: ``[{key: raw value}, ...]`` ([{}] for none)."""
    spec = parse_set(items)
    keys = list(spec)
    return [dict(zip(keys, combo)) for combo in itertools.product(*(spec[k] for k in keys))]


def apply(hp: dict[str, Any], overrides: dict[str, str]) -> dict[str, Any]:
    """A copy of ``hp`` with every ``key=raw value`` set (dotted keys go into mappings)."""
    return set_values(hp, {k: parse_value(v) for k, v in overrides.items()})


def set_values(hp: dict[str, Any], values: dict[str, Any]) -> dict[str, Any]:
    """A copy of ``hp`` with every (dotted) ``key`` set to its already parsed value."""
    out = copy.deepcopy(hp)
    for key, value in values.items():
        *path, last = key.split(".")
        node = out
        for part in path:
            node = node.setdefault(part, {})
            if not isinstance(node, dict):
                raise ValueError(f"{key}: {part!r} is not a mapping in the config")
        node[last] = value
    return out


def single_values(items: tuple[str, ...] | list[str]) -> dict[str, str]:
    """The overrides of one run; ValueError if a key has several values (that is a sweep)."""
    spec = parse_set(items)
    multi = [k for k, v in spec.items() if len(v) > 1]
    if multi:
        raise ValueError(f"--set {multi[0]} has {len(spec[multi[0]])} values: a sweep, which needs --seeds or --ray")
    return {k: v[0] for k, v in spec.items()}


def parse_seeds(text: str) -> list[int]:
    """``--seeds 0,1,2`` -> [0, 1, 2] (integers >= 0)."""
    try:
        seeds = [int(s) for s in text.split(",") if s.strip()]
    except ValueError:
        raise ValueError(f"--seeds {text!r}: expected comma-separated integers, e.g. 0,1,2,3") from None
    if not seeds or any(s < 0 for s in seeds):
        raise ValueError(f"--seeds {text!r}: expected comma-separated integers >= 0")
    return seeds
