"""Closed-loop rollouts of any ``predict``-able agent (PID or SB3 model) on pinned episodes.

The native batched env applies one ``options`` dict to every sub-env, but a benchmark pins a
different plant and reference per episode, so here N single envs run in lock step and the
agent sees the stacked observations: one batched ``predict`` per control step, as in
SB3's ``evaluate_policy``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

import pneumatic_gym  # noqa: F401  (registers the env ids)


@dataclass
class Episode:
    """What to run: env kwargs (e.g. randomize), reset seed and options (params, reference, x0_m)."""

    env_kwargs: dict[str, Any]
    seed: int
    options: dict[str, Any]


def kinds_in_turn(seeds, env_kwargs: dict, **options) -> list[Episode]:
    """One episode per reset seed, the reference kinds (references.KINDS) in turn: the
    training distribution's episodes of tuning, validation and held-out checks; ``options``
    (e.g. ``params``) go to every reset."""
    from pneumatic_gym.envs.references import KINDS

    return [
        Episode(dict(env_kwargs), int(s), {"reference": {"kind": KINDS[k % len(KINDS)]}, **options})
        for k, s in enumerate(seeds)
    ]


TRACE_KEYS = ("x_m", "v_m_per_s", "ref", "force_n", "air_kg", "p1_pa", "p2_pa")


def rollout(
    agent, env_id: str, episodes: list[Episode], n_steps: int, progress=None, envs: list | None = None
) -> list[dict[str, np.ndarray]]:
    """Run every episode for ``n_steps`` control steps (or until a fault); returns per episode
    arrays over the steps: the TRACE_KEYS of ``info`` (SI), ``currents_a[T, 2]``,
    ``actions[T, 2]`` (clipped to [-1, 1]) and ``fault`` (bool), plus ``reset_info``.
    ``envs``: one env per episode, made with its env_kwargs, to reuse (left open)."""
    own = envs is None
    if envs is None:
        envs = [gym.make(env_id, **ep.env_kwargs) for ep in episodes]
    try:
        first, traces = [], []
        for env, ep in zip(envs, episodes):
            o, info = env.reset(seed=ep.seed, options=ep.options)
            first.append(o)
            traces.append({"reset_info": info, "fault": False, "rows": []})
        obs = np.stack(first)
        alive = np.ones(len(envs), dtype=np.bool_)
        start = np.ones(len(envs), dtype=np.bool_)
        for _ in range(n_steps):
            act, _ = agent.predict(obs, state=None, episode_start=start, deterministic=True)
            act = np.clip(np.asarray(act, dtype=np.float32).reshape(len(envs), 2), -1.0, 1.0)
            start[:] = False
            for i in np.flatnonzero(alive):
                o, _, term, trunc, info = envs[i].step(act[i])
                obs[i] = o
                traces[i]["rows"].append([info[k] for k in TRACE_KEYS] + list(info["currents_a"]) + list(act[i]))
                if term:
                    traces[i]["fault"] = True
                    alive[i] = False
                elif trunc:
                    alive[i] = False
            if progress is not None:
                progress.update(1)
            if not alive.any():
                break
    finally:
        if own:
            for env in envs:
                env.close()
    out = []
    for tr in traces:
        a = np.asarray(tr["rows"], dtype=float).reshape(-1, len(TRACE_KEYS) + 4)
        d = {k: a[:, j] for j, k in enumerate(TRACE_KEYS)}
        d["currents_a"] = a[:, len(TRACE_KEYS) : len(TRACE_KEYS) + 2]
        d["actions"] = a[:, len(TRACE_KEYS) + 2 :]
        d["fault"] = tr["fault"]
        d["reset_info"] = tr["reset_info"]
        out.append(d)
    return out
