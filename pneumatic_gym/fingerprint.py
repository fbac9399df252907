"""A behavioural fingerprint of the simulator: a hash of what it computes, not of its sources.

Tuned gains and trained policies are valid for the plant they were fitted on. A hash of the
package sources calls them stale after any edit (a comment, a pure refactor); this one hashes
the full-precision bytes of a fixed set of runs instead, so it changes exactly when a number
the controllers could see changes:

* the ``paper`` preset (packed kernel vector of the version-0.1 fields, and any later
  option field set off its default) and open-loop runs of the paper's simulations
  (a), (b), (h) and (k): valve flow, friction, loads, the 250 N hits, the pressurized start;
* both registered tasks with domain randomization: one seeded episode per reference kind,
  driven by a fixed action program, recording observations, the reward and the true state.

Bit-identical results on the same machine give the same fingerprint; another CPU model may
round the last bit differently (the numba kernels are compiled for the host).
"""

from __future__ import annotations

import hashlib
from functools import lru_cache

import numpy as np

from . import layout as L

FINGERPRINT_RUNS = ("a", "b", "h", "k")
"""Paper simulations hashed (see :func:`pneumatic_gym.paper_scenarios`)."""
ENV_STEPS = 300
"""Control steps of every hashed env episode."""


def _actions(k: int) -> np.ndarray:
    """The fixed action program: two out-of-phase sweeps through the dead band and saturation."""
    t = k * 1e-3
    a = 1.2 * np.sin(2 * np.pi * 5.0 * t)
    return np.array([a, -0.9 * np.cos(2 * np.pi * 3.0 * t)], dtype=np.float32)


def _hash_simulations(h) -> None:
    from .paper_runs import paper_scenarios
    from .params import ActuatorParams
    from .simulate import simulate

    paper = ActuatorParams.paper()
    h.update(np.asarray(paper.pack()[: L.NP_V1], dtype=np.float64).tobytes())
    # an option left at its default computes what version 0.1 computed (its own tests show
    # that), so adding one keeps every tuned gain and trained policy valid
    defaults = ActuatorParams()
    for name in ActuatorParams.field_names()[L.NP_V1 :]:
        if getattr(paper, name) != getattr(defaults, name):
            h.update(f"{name}={getattr(paper, name)!r}".encode())
    runs = paper_scenarios()
    for key in FINGERPRINT_RUNS:
        kw = dict(runs[key], duration_s=0.05)
        tr = simulate(**kw)
        for name in ("x", "v", "p1", "p2", "T1", "T2", "xs1", "xs2", "friction", "air_kg"):
            h.update(np.ascontiguousarray(getattr(tr, name), dtype=np.float64).tobytes())


def _hash_envs(h) -> None:
    import warnings

    import gymnasium as gym

    from .envs import ENV_IDS
    from .envs.references import KINDS
    from .physics.friction import PassivityWarning

    for env_id in ENV_IDS:
        # the hashed envs are the paper preset's, not passive by design: every training run
        # records this fingerprint, and the warning in its log would be about a plant it never drew
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", PassivityWarning)
            env = gym.make(env_id, randomize=True)
        for j, kind in enumerate(KINDS):
            obs, _ = env.reset(seed=j, options={"reference": {"kind": kind}})
            rows = [obs.astype(np.float64)]
            for k in range(ENV_STEPS):
                obs, r, term, trunc, info = env.step(_actions(k))
                rows.append(
                    np.concatenate(
                        [
                            obs.astype(np.float64),
                            [r, info["x_m"], info["p1_pa"], info["p2_pa"], info["force_n"], info["air_kg"]],
                        ]
                    )
                )
                if term or trunc:
                    break
            h.update(np.concatenate(rows).tobytes())
        env.close()


@lru_cache(maxsize=1)
def behaviour_fingerprint() -> str:
    """sha256 (first 16 hex digits) of the fixed runs above; about 1 s with compiled kernels."""
    h = hashlib.sha256()
    _hash_simulations(h)
    _hash_envs(h)
    return h.hexdigest()[:16]
