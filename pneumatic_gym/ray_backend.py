"""One parallel engine for sweeps, robustness maps and calibration: Ray, or in-process.

``Engine.map(fn, items)`` runs ``fn(item)`` for every item and returns one :class:`Outcome`
per item, in order: a failed item (an exception, or a worker process that died) is reported
there and the others go on. With ``use_ray=True`` every call is a Ray task on an embedded
local Ray instance (``workers`` CPUs, no dashboard) or on the cluster at ``address``
(``ray start --head`` on one machine, ``ray start --address HEAD:6379`` on the others; see
docs/distributed.md); without it the items run one after the other in this process, so
every feature works without Ray installed. Ray is imported lazily, only here.

``fn`` must be a module-level function (Ray pickles it by reference); it should return
small, picklable results. Each task asks for ``num_cpus`` CPUs (1: the project's training
and rollouts are single-threaded) so that Ray never runs more tasks than cores.
"""

from __future__ import annotations

import os
import sys
import time
import traceback
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

REPO_ROOT = Path(__file__).resolve().parent.parent
INSTALL_HINT = 'pip install "pneumatic_gym[ray]" (or, in this repository: pip install -c constraints.txt -e ".[ray]")'


class RayMissingError(ImportError):
    """Ray was asked for (``--ray``, ``--address``) but is not installed."""


def require_ray(what: str = "--ray"):
    """The ``ray`` module, or :class:`RayMissingError` saying how to install it."""
    try:
        import ray
    except ImportError as exc:
        raise RayMissingError(f"{what} needs Ray, which is not installed: {INSTALL_HINT}") from exc
    return ray


def require_tune(what: str = "hyperparameter search"):
    """``ray.tune`` and Optuna (the search algorithm), or :class:`RayMissingError`."""
    require_ray(what)
    try:
        import optuna  # noqa: F401
        from ray import tune
    except ImportError as exc:
        raise RayMissingError(f"{what} needs Ray Tune and Optuna ({exc}): {INSTALL_HINT}") from exc
    return tune


def init_ray(address: str | None = None, workers: int | None = None):
    """Connect to ``address`` (a running cluster; ``"auto"``: the one on this machine) or start
    an embedded local instance with ``workers`` CPUs (default: all cores). Reuses an
    instance that is already up. Workers get the repository on PYTHONPATH, so they import
    ``pneumatic_gym``, ``studies`` and the shipped ``agents/policies`` from any working directory (on a cluster the checkout must
    lie at the same path on every node; docs/distributed.md)."""
    ray = require_ray("--address" if address else "--ray")
    if ray.is_initialized():
        return ray
    path = os.pathsep.join([str(REPO_ROOT)] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p])
    runtime_env = {"env_vars": {"PYTHONPATH": path}}
    if address:
        try:
            ray.init(address=address, runtime_env=runtime_env, log_to_driver=True)
        except ConnectionError as exc:
            raise ValueError(
                f"--address {address}: no Ray cluster to attach to ({exc}); start one with "
                "`ray start --head` (docs/distributed.md) or leave --address out for a local instance"
            ) from None
    else:
        ray.init(
            num_cpus=workers or os.cpu_count(), include_dashboard=False, runtime_env=runtime_env, log_to_driver=True
        )
    return ray


@dataclass
class Outcome:
    """The result of one item: ``value`` when ``ok``, else ``error`` (one line) and ``detail``."""

    item: Any
    ok: bool
    value: Any = None
    error: str = ""
    detail: str = ""
    seconds: float = 0.0
    """wall time of the call [s] (in-process: measured here; Ray: measured in the worker)"""


def _timed(fn: Callable, item) -> tuple[Any, float]:
    t0 = time.perf_counter()
    return fn(item), time.perf_counter() - t0


class Engine:
    """Where ``map`` runs: ``use_ray=False`` in this process, else Ray (local or ``address``)."""

    def __init__(
        self,
        use_ray: bool = False,
        address: str | None = None,
        workers: int | None = None,
        num_cpus: float = 1.0,
        log: Callable[[str], None] | None = None,
    ):
        self.use_ray = bool(use_ray or address)
        self.address, self.workers, self.num_cpus = address, workers, num_cpus
        self.log = log if log is not None else (lambda s: print(s, file=sys.stderr, flush=True))
        self._on_done: Callable[[Outcome], None] | None = None
        if self.use_ray:
            init_ray(address, workers)

    def describe(self) -> str:
        if not self.use_ray:
            return "in-process (serial)"
        import ray

        cpus = int(ray.cluster_resources().get("CPU", 0))
        return f"Ray {'cluster ' + self.address if self.address else 'local instance'}, {cpus} CPUs"

    def map(
        self,
        fn: Callable,
        items: Iterable,
        label: Callable[[Any], str] = str,
        desc: str = "task",
        on_done: Callable[[Outcome], None] | None = None,
    ) -> list[Outcome]:
        """``fn(item)`` for every item, outcomes in item order; logs each completion (``desc``
        i/n label, seconds) and passes it to ``on_done`` as it arrives (a sweep records each
        finished trial at once, so a killed driver loses none)."""
        items = list(items)
        run = self._map_ray if self.use_ray else self._map_serial
        self._on_done = on_done
        return run(fn, items, label, desc)

    def _done(self, k: int, n: int, desc: str, name: str, out: Outcome) -> None:
        state = f"done in {out.seconds:.1f} s" if out.ok else f"FAILED: {out.error}"
        self.log(f"[{desc} {k}/{n}] {name}: {state}")
        if self._on_done is not None:
            self._on_done(out)

    def _map_serial(self, fn, items, label, desc) -> list[Outcome]:
        outs = []
        for k, item in enumerate(items, 1):
            t0 = time.perf_counter()
            try:
                value, sec = _timed(fn, item)
                out = Outcome(item, True, value, seconds=sec)
            except Exception as exc:  # one failed item must not stop the others
                out = Outcome(
                    item,
                    False,
                    error=f"{type(exc).__name__}: {exc}",
                    detail=traceback.format_exc(),
                    seconds=time.perf_counter() - t0,
                )
            outs.append(out)
            self._done(k, len(items), desc, label(item), out)
        return outs

    def _map_ray(self, fn, items, label, desc) -> list[Outcome]:
        import ray

        # max_retries=0: a crashed worker is reported, not silently re-run (a sweep resumes it)
        task = ray.remote(num_cpus=self.num_cpus, max_retries=0)(_timed)
        fn_ref = ray.put(fn)
        refs = {task.remote(fn_ref, item): j for j, item in enumerate(items)}
        outs: list[Outcome | None] = [None] * len(items)
        pending, k = list(refs), 0
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            j = refs[ready[0]]
            try:
                value, sec = ray.get(ready[0])
                out = Outcome(items[j], True, value, seconds=sec)
            except Exception as exc:  # RayTaskError (raised in fn) or a dead worker
                cause = getattr(exc, "cause", None) or exc
                msg = str(cause).strip().splitlines()
                out = Outcome(
                    items[j], False, error=f"{type(cause).__name__}: {msg[-1] if msg else ''}", detail=str(exc)
                )
            outs[j] = out
            k += 1
            self._done(k, len(items), desc, label(items[j]), out)
        return outs  # type: ignore[return-value]


class ObjectiveMap:
    """A map-like ``workers`` for scipy optimizers (``differential_evolution(..., workers=m)``):
    evaluates the module-level objective ``fn(x) -> (value, extra)`` of every candidate on
    ``engine`` and hands each ``(x, value, extra)`` to ``record`` here, in order (the archive
    stays in the driver). scipy passes its own wrapped callable; it is not used, because the
    workers need ``fn``, not the archiving object. A failed candidate scores ``inf``. Generic
    over the objective, so calibration and system identification share it."""

    def __init__(self, fn: Callable, engine: Engine, record: Callable | None = None, desc: str = "candidate"):
        self.fn, self.engine, self.record, self.desc = fn, engine, record, desc

    def __call__(self, _wrapped, candidates) -> list[float]:
        import numpy as np

        xs = [np.asarray(x, dtype=float).copy() for x in candidates]
        outs = self.engine.map(self.fn, xs, label=lambda x: f"x[0]={x[0]:.4g}", desc=self.desc)
        vals = []
        for x, out in zip(xs, outs):
            value, extra = out.value if out.ok else (float("inf"), None)
            if self.record is not None:
                self.record(x, value, extra)
            vals.append(value)
        return vals
