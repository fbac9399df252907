"""Env throughput at 1 ms control, full paper model, randomization on.

Measures, in one process and on the same machine state: the bare kernel (``advance``
over one control step), the single env through ``gym.make`` (all wrappers), the bare env
(``.unwrapped``), and the batched env (``make_vec``) at N envs. Prints steps/s and the
Python overhead per step (env time minus kernel time).

    python -m bench.bench_env [--steps 20000] [--num-envs 256] [--task position]
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import gymnasium as gym
import numpy as np

import pneumatic_gym  # noqa: F401  (registers the envs)
from pneumatic_gym import cli
from pneumatic_gym import layout as L
from pneumatic_gym.envs import ENV_IDS, env_id_of
from pneumatic_gym.integrator import advance

TASKS = sorted(set(ENV_IDS.values()))


@dataclass
class Args:
    """Env throughput at 1 ms control: kernel, single env, bare env, no-op kernel, batched env."""

    steps: int = 20000
    """control steps of each single-env measurement"""
    num_envs: int = 256
    """envs of the batched env (make_vec)"""
    vec_steps: int = 200
    """batched steps of each make_vec measurement"""
    task: str = "position"
    """task: position or force"""
    cpu_time: bool = False
    """time with process_time (robust on a shared machine; sums threads for the batch)"""

    def __post_init__(self):
        if self.task not in TASKS:
            raise ValueError(f"--task {self.task!r}: valid {TASKS}")
        for k in ("steps", "num_envs", "vec_steps"):
            if getattr(self, k) < 1:
                raise ValueError(f"--{k.replace('_', '-')} = {getattr(self, k)}: must be >= 1")


def _actions(n, shape, seed=0):
    # a smooth random policy: keeps the valves busy without slamming into the stops forever
    rng = np.random.default_rng(seed)
    t = np.arange(n).reshape((n,) + (1,) * len(shape)) * 1e-3
    f, ph = 1.0 + rng.uniform(size=shape), rng.uniform(0, 2 * np.pi, size=shape)
    return (0.6 * np.sin(2 * np.pi * f * t + ph)).astype(np.float32)


_clock = time.perf_counter


def bench_kernel(env, acts):
    u = env.unwrapped
    b = u._b
    s, h, p = b.states[0].copy(), b.hists[0].copy(), b.prms[0].copy()
    d = np.zeros(L.ND)
    imax = u.spec_task.max_current_a
    t0 = _clock()
    for a in acts:
        advance(s, h, p, float(a[0]) * imax, float(a[1]) * imax, 0.0, b.h, b.n_sub, d)
    return len(acts) / (_clock() - t0)


def bench_overhead(env_id, acts):
    """The env with the physics kernel swapped for a no-op jitted function of the same
    signature: what the env itself costs per step (dispatch included)."""
    import numba

    from pneumatic_gym.envs import servo_env

    @numba.njit
    def _noop(state, hist, prm, i1, i2, f_ext, h, n_sub, diag):
        state[L.HEAD] = state[L.HEAD]

    real = servo_env.advance
    servo_env.advance = _noop
    try:
        env = gym.make(env_id)
        rate = bench_env(env, acts[:2000])  # compile
        rate = bench_env(env, acts)
    finally:
        servo_env.advance = real
    return rate


def bench_env(env, acts):
    env.reset(seed=0)
    t0 = _clock()
    for a in acts:
        _, _, term, trunc, _ = env.step(a)
        if term or trunc:
            env.reset()
    return len(acts) / (_clock() - t0)


def bench_vec(task, n_envs, steps, parallel=None):
    env = gym.make_vec(env_id_of(task), num_envs=n_envs, parallel=parallel)
    env.reset(seed=0)
    acts = _actions(steps, (n_envs, 2))
    env.step(acts[0])
    t0 = _clock()
    for a in acts:
        env.step(a)
    rate = steps * n_envs / (_clock() - t0)
    env.close()
    return rate


def main(argv=None):
    a = cli.parse(Args, argv, description=__doc__, prog="python -m bench.bench_env")
    global _clock
    _clock = time.process_time if a.cpu_time else time.perf_counter
    env_id = env_id_of(a.task)
    env = gym.make(env_id)
    env.reset(seed=0)
    acts = _actions(a.steps, (2,))
    bench_env(env, acts[:500])  # warm up (JIT cache load, first-step checker)
    k = bench_kernel(env, acts)
    s = bench_env(env, acts)
    r = bench_env(env.unwrapped, acts)
    o = bench_overhead(env_id, acts)
    print(f"clock: {'process_time (CPU s)' if a.cpu_time else 'perf_counter (wall s)'}")
    print(f"kernel only (advance, 1 ms, n_sub={env.unwrapped.n_substeps}): {k:10.0f} steps/s  ({1e6 / k:.2f} us/step)")
    print(f"gym.make single env:                    {s:10.0f} steps/s  (overhead {1e6 / s - 1e6 / k:.2f} us/step)")
    print(f"unwrapped single env:                   {r:10.0f} steps/s  (overhead {1e6 / r - 1e6 / k:.2f} us/step)")
    print(f"env with a no-op kernel:                {o:10.0f} steps/s  (pure env overhead {1e6 / o:.2f} us/step)")
    for par in (False, True):
        v = bench_vec(a.task, a.num_envs, a.vec_steps, par)
        print(
            f"make_vec N={a.num_envs} {'parallel' if par else 'serial  '}:            {v:10.0f} env-steps/s ({1e6 / v:.2f} us/env-step)"
        )
    for other in ("InvertedPendulum-v5",):
        try:
            e = gym.make(other)
        except Exception as exc:  # mujoco not installed
            print(f"{other}: not available ({type(exc).__name__})")
            continue
        e.reset(seed=0)
        t0 = _clock()
        for _ in range(a.steps):
            _, _, te, tr, _ = e.step(e.action_space.sample())
            if te or tr:
                e.reset()
        print(f"{other}: {a.steps / (_clock() - t0):10.0f} steps/s")


if __name__ == "__main__":
    main()
