"""Hyperparameter search on Ray Tune: Optuna's TPE sampler, ASHA (or median) early stopping.

    python -m pneumatic_gym.rl.hpsearch --algo ppo                          # pneumatic_gym/rl/configs/search/ppo.yml, local Ray
    python -m pneumatic_gym.rl.hpsearch --algo ppo --address auto           # on a running cluster
    python -m pneumatic_gym.rl.hpsearch --resume runs/hpsearch/ppo_ServoPneumatic-v0   # continue a killed search
    python train.py --config runs/hpsearch/ppo_ServoPneumatic-v0/best/ppo.yml --name tuned

The search space, the budget, the validation set and the scheduler come from
``pneumatic_gym/rl/configs/search/<algo>.yml`` (section = env id; the file documents its keys). Every trial
trains with pneumatic_gym/rl/training.py's ``train`` (the code of train.py) for ``budget.total_timesteps``
env steps and reports, every ``budget.report_every`` steps, the mean ITAE of the deterministic
policy on the **validation episodes**: the training distribution (domain randomization on,
every reference kind in turn) on reset seeds ``validation.seed + k`` (5000-5047 by default).
Those are neither training draws (the training envs' streams are seeded with ``seed + i``
for sub-env i < n_envs, its evaluation env with ``seed + 10000``: checked disjoint here) nor
the benchmark suite (pneumatic_gym/benchmark/suite.py: its own references and plants from ``SUITE_SEED``), nor
the baselines' tuning episodes (seeds 0-23). The scheduler stops trials that lag at a rung.

Writes, under ``--out``: the Tune experiment (trial folders, each with its run folder),
``trials.csv`` (every trial's config and last metrics), ``best.json`` and ``best/<algo>.yml``:
the base config with the best trial's values, in the pneumatic_gym/rl/configs/ format (``train.py --config``).
"""

from __future__ import annotations

import json
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from pneumatic_gym import cli
from pneumatic_gym.atomic import atomic_write_text
from pneumatic_gym.benchmark.report import dump_json
from pneumatic_gym.rl.config import ALGOS, ConfigError, load_hyperparams_file, validate
from pneumatic_gym.rl.training import EVAL_SEED_OFFSET
from pneumatic_gym.runs import make_run_dir

SEARCH_DIR = Path(__file__).resolve().parent / "configs" / "search"
METRIC = "val_itae"
"""The objective: mean ITAE over the validation episodes [m s^2 (position) or N s^2 (force)], minimised."""
_DISTRIBUTIONS = ("loguniform", "uniform", "randint", "choice")


@dataclass
class Args:
    """Search RL hyperparameters on Ray Tune (Optuna sampler, ASHA early stopping) on validation episodes."""

    algo: str = "ppo"
    """ppo or sac: the search space is pneumatic_gym/rl/configs/search/<algo>.yml unless --space is given"""
    env_id: str = "ServoPneumatic-v0"
    """task (section of the search file)"""
    space: str | None = None
    """search file (default pneumatic_gym/rl/configs/search/<algo>.yml)"""
    out: str | None = None
    """output folder (default runs/hpsearch/<algo>_<env id>)"""
    resume: str | None = None
    """output folder of a search to continue (unfinished and errored trials are resumed)"""
    num_samples: int | None = None
    """trials (override of the file's num_samples)"""
    total_timesteps: int | None = None
    """env steps per trial (override of budget.total_timesteps)"""
    report_every: int | None = None
    """env steps between validation reports (override of budget.report_every)"""
    n_envs: int | None = None
    """override of the base config's n_envs"""
    validation_episodes: int | None = None
    """override of validation.episodes"""
    validation_steps: int | None = None
    """control steps per validation episode (default: the registered episode length)"""
    seed: int = 1
    """training seed of every trial and seed of the sampler"""
    address: str | None = None
    """Ray cluster (auto, or HEAD:6379 of ray start --head); default: an embedded local instance"""
    workers: int | None = None
    """CPUs of the local Ray instance = trials at once (default: all cores)"""
    verbose: int = 1
    """Ray Tune's progress output: 0 silent, 1 status tables, 2 every report"""

    def __post_init__(self):
        if self.algo not in ALGOS:
            raise ValueError(f"--algo {self.algo!r}: valid {list(ALGOS)}")
        for k in (
            "num_samples",
            "total_timesteps",
            "report_every",
            "n_envs",
            "validation_episodes",
            "validation_steps",
            "workers",
        ):
            v = getattr(self, k)
            if v is not None and v < 1:
                raise ValueError(f"--{k.replace('_', '-')} = {v}: must be >= 1")


VALIDATION = {"seed": 5000, "episodes": 48}
"""The policies' validation episodes: reset seeds 5000-5047 of the training distribution."""


def load_search(path: Path | str, env_id: str) -> dict[str, Any]:
    """The section ``env_id`` of a search file, checked, with ``base`` read into ``hp``."""
    path = Path(path)
    if not path.exists():
        raise ConfigError(f"{path}: no such search file")
    data = yaml.safe_load(path.read_text()) or {}
    if env_id not in data:
        raise ConfigError(f"{path}: no section for env id {env_id!r}; sections: {sorted(data)}")
    sec = dict(data[env_id])
    for key in ("base", "space", "budget"):
        if key not in sec:
            raise ConfigError(f"{path}[{env_id}]: missing {key!r}")
    for name, dist in sec["space"].items():
        if not isinstance(dist, dict) or len(dist) != 1 or next(iter(dist)) not in _DISTRIBUTIONS:
            raise ConfigError(
                f"{path}[{env_id}]: space.{name} = {dist!r}; expected one of {{{'|'.join(_DISTRIBUTIONS)}: [...]}}"
            )
        kind, vals = next(iter(dist.items()))
        if kind != "choice" and (len(vals) != 2 or not vals[0] < vals[1]):
            raise ConfigError(f"{path}[{env_id}]: space.{name}.{kind} = {vals!r}; expected [lo, hi] with lo < hi")
    sec["base_path"] = str((path.parent / sec["base"]).resolve())
    sec.setdefault("validation", dict(VALIDATION))
    sec.setdefault("scheduler", {"name": "asha", "grace_period": 2, "reduction_factor": 2})
    sec.setdefault("num_samples", 8)
    return sec


def tune_space(space: dict[str, dict]) -> dict:
    from ray import tune

    make = {
        "loguniform": lambda v: tune.loguniform(*v),
        "uniform": lambda v: tune.uniform(*v),
        "randint": lambda v: tune.randint(*v),
        "choice": lambda v: tune.choice(list(v)),
    }
    return {name: make[kind](vals) for name, dist in space.items() for kind, vals in dist.items()}


def validation_seeds(validation: dict) -> list[int]:
    return list(range(int(validation["seed"]), int(validation["seed"]) + int(validation["episodes"])))


def check_disjoint(seed: int, n_envs: int, val_seeds: list[int]) -> None:
    """The validation reset seeds must not seed a training stream (sub-envs ``seed + i``,
    the evaluation env ``seed + EVAL_SEED_OFFSET``)."""
    train_streams = set(range(seed, seed + n_envs)) | {seed + EVAL_SEED_OFFSET}
    clash = sorted(train_streams & set(val_seeds))
    if clash:
        raise ValueError(
            f"validation seeds {val_seeds[0]}..{val_seeds[-1]} overlap the training streams of seed "
            f"{seed} with {n_envs} envs at {clash[:5]}: choose another --seed or validation.seed"
        )


def validation_episodes(env_id: str, hp: dict, val_seeds: list[int]):
    """The training distribution (the config's env kwargs, randomization on), one reference
    kind after the other, on the validation reset seeds."""
    from pneumatic_gym.benchmark.rollout import kinds_in_turn

    kw = {**(hp.get("env_kwargs") or {}), **(hp.get("eval_env_kwargs") or {}), "randomize": True}
    return kinds_in_turn(val_seeds, kw)


def validation_score(model, env_id: str, hp: dict, episodes, n_steps: int) -> dict:
    """Mean ITAE and RMSE (SI) of the model's deterministic policy, behind the training
    normalizer and the residual's baseline as evaluate.py would run it."""
    from pneumatic_gym.rl.loading import NormalizedModel

    agent: Any = NormalizedModel(model, model.get_env())
    if hp.get("residual"):
        from pneumatic_gym.rl.residual import wrap_residual

        agent = wrap_residual(agent, hp["residual"], env_id, episodes[0].env_kwargs.get("nominal_params"))
    s = episode_scores(agent, env_id, episodes, n_steps)
    return {METRIC: s["itae"], "val_rmse": s["rmse"], "val_faults": int(s["faults"])}


def episode_scores(agent, env_id: str, episodes, n_steps: int) -> dict[str, float]:
    """Mean ITAE and RMSE (SI) and the fault count of ``agent`` (SB3's predict) over ``episodes``."""
    import gymnasium as gym
    import numpy as np

    from pneumatic_gym.benchmark.metrics import itae
    from pneumatic_gym.benchmark.rollout import rollout
    from pneumatic_gym.envs import task_of

    key = "force_n" if task_of(env_id) == "force" else "x_m"
    env = gym.make(env_id, **episodes[0].env_kwargs)
    dt = float(env.unwrapped.control_dt_s)  # type: ignore[attr-defined]
    env.close()
    vals, rmse, faults = [], [], 0
    for tr in rollout(agent, env_id, episodes, n_steps):
        e = tr["ref"] - tr[key]
        vals.append(itae(e, dt))
        rmse.append(float(np.sqrt(np.mean(e**2))))
        faults += bool(tr["fault"])
    return {"itae": float(np.mean(vals)), "rmse": float(np.mean(rmse)), "faults": float(faults)}


def _report_callback(env_id: str, hp: dict, episodes, n_steps: int, every: int):
    from ray import tune
    from stable_baselines3.common.callbacks import BaseCallback

    class Report(BaseCallback):
        """Every ``every`` env steps: the validation score to Ray Tune (one scheduler rung)."""

        def __init__(self):
            super().__init__()
            self.last = 0

        def _on_step(self) -> bool:
            if self.num_timesteps - self.last >= every:
                self.last = self.num_timesteps
                tune.report(
                    {
                        **validation_score(self.model, env_id, hp, episodes, n_steps),
                        "timesteps": int(self.num_timesteps),
                    }
                )
            return True

    return Report()


def trainable(config: dict, setup: dict) -> None:
    """One Tune trial: the base config with the sampled values, trained by pneumatic_gym/rl/training.py."""
    from ray import tune

    from pneumatic_gym.provenance import FINGERPRINT_KEY, simulator_fingerprint
    from pneumatic_gym.rl.overrides import set_values
    from pneumatic_gym.rl.training import train, versions

    hp = set_values(setup["hp"], config)
    hp["total_timesteps"] = setup["total_timesteps"]
    validate(hp, setup["algo"], where="search sample")
    run = Path(tune.get_context().get_trial_dir()) / "run"
    args = {
        "algo": setup["algo"],
        "env_id": setup["env_id"],
        "name": run.name,
        "runs_dir": str(run.parent),
        "resume": None,
        "seed": setup["seed"],
        "total_timesteps": None,
        "n_envs": None,
        "config_dir": None,
        "eval_freq": 0,
        "eval_episodes": 1,
        "checkpoint_freq": 0,
        "torch_threads": 1,
        "progress_bar": False,
    }
    cfg = {
        "args": args,
        "hyperparams": hp,
        "versions": versions(),
        FINGERPRINT_KEY: simulator_fingerprint(),
        "created": time.strftime("%Y-%m-%dT%H:%M:%S"),
    }
    from pneumatic_gym.rl.training import write_config

    run.mkdir(parents=True, exist_ok=True)  # Ray's trial folder is this trial's own
    write_config(run, cfg)
    episodes = validation_episodes(setup["env_id"], hp, setup["val_seeds"])
    cb = _report_callback(setup["env_id"], hp, episodes, setup["n_steps"], setup["report_every"])
    train(cfg, run, progress_bar=False, extra_callbacks=(cb,))


def _scheduler(spec: dict, max_t: int):
    from ray.tune.schedulers import ASHAScheduler, MedianStoppingRule

    name = spec.get("name", "asha")
    if name == "asha":
        return ASHAScheduler(
            time_attr="training_iteration",
            max_t=max_t,
            grace_period=int(spec.get("grace_period", 1)),
            reduction_factor=float(spec.get("reduction_factor", 2)),
        )
    if name == "median":
        return MedianStoppingRule(
            time_attr="training_iteration",
            grace_period=int(spec.get("grace_period", 1)),
            min_samples_required=int(spec.get("min_samples_required", 3)),
        )
    raise ConfigError(f"scheduler.name = {name!r}: valid asha, median")


def search(args: Args) -> dict:
    """Run (or resume) the search; returns best.json's content."""
    from pneumatic_gym.ray_backend import init_ray, require_tune

    tune = require_tune("python -m pneumatic_gym.rl.hpsearch")
    from ray.tune.search.optuna import OptunaSearch

    if args.resume:
        out = Path(args.resume).resolve()
        setup = json.loads((out / "setup.json").read_text())
    else:
        out = Path(args.out or f"runs/hpsearch/{args.algo}_{args.env_id}").resolve()
        setup = _setup(args)
        if (out / "setup.json").exists():
            raise FileExistsError(f"{out} holds a search; pass --resume {out} or choose another --out")
        # one mkdir: of two searches starting on one --out exactly one gets the folder
        make_run_dir(
            out,
            "it holds no setup.json (not a search folder, or another search is starting in it); choose another --out",
        )
        atomic_write_text(out / "setup.json", json.dumps(setup, indent=1))
    init_ray(args.address, args.workers)
    fn = tune.with_resources(tune.with_parameters(trainable, setup=setup), {"cpu": 1})
    exp = out / "tune"
    if args.resume and tune.Tuner.can_restore(str(exp)):
        tuner = tune.Tuner.restore(str(exp), trainable=fn, resume_unfinished=True, resume_errored=True)
    else:
        max_t = max(1, setup["total_timesteps"] // setup["report_every"])
        tuner = tune.Tuner(
            fn,
            param_space=tune_space(setup["space"]),
            tune_config=tune.TuneConfig(
                metric=METRIC,
                mode="min",
                num_samples=setup["num_samples"],
                search_alg=OptunaSearch(seed=setup["seed"]),
                scheduler=_scheduler(setup["scheduler"], max_t),
            ),
            run_config=tune.RunConfig(
                name=exp.name,
                storage_path=str(exp.parent),
                verbose=args.verbose,
                failure_config=tune.FailureConfig(max_failures=0),
            ),
        )
    t0 = time.perf_counter()
    grid = tuner.fit()
    return write_results(grid, setup, out, time.perf_counter() - t0)


def _setup(args: Args) -> dict:
    """Everything a trial needs, JSON-able (saved for --resume)."""
    from pneumatic_gym.envs import ENV_IDS, MAX_EPISODE_STEPS

    if args.env_id not in ENV_IDS:
        raise ValueError(f"--env-id {args.env_id!r}: valid {list(ENV_IDS)}")
    path = Path(args.space) if args.space else SEARCH_DIR / f"{args.algo}.yml"
    sec = load_search(path, args.env_id)
    hp = load_hyperparams_file(sec["base_path"], args.algo, args.env_id)
    from pneumatic_gym.rl.train import env_files

    env_files(hp, Path(sec["base_path"]).parent)  # JSON paths -> the values, as train.py
    if hp.get("residual"):  # as train.py: freeze the baseline's gains and behaviour hash, once per search
        from pneumatic_gym.rl.residual import freeze_base

        hp["residual"] = freeze_base(hp["residual"], args.env_id)
    if args.n_envs:
        hp["n_envs"] = args.n_envs
    val = dict(sec["validation"])
    if args.validation_episodes:
        val["episodes"] = args.validation_episodes
    seeds = validation_seeds(val)
    check_disjoint(args.seed, int(hp["n_envs"]), seeds)
    budget = sec["budget"]
    total = int(args.total_timesteps or budget["total_timesteps"])
    every = int(args.report_every or budget.get("report_every", total))
    if every > total:
        raise ValueError(f"report_every = {every} > total_timesteps = {total}: no report would reach the scheduler")
    return {
        "algo": args.algo,
        "env_id": args.env_id,
        "search_file": str(path.resolve()),
        "base": sec["base_path"],
        "hp": hp,
        "space": sec["space"],
        "scheduler": sec["scheduler"],
        "validation": val,
        "val_seeds": seeds,
        "num_samples": int(args.num_samples or sec["num_samples"]),
        "total_timesteps": total,
        "report_every": every,
        "n_steps": args.validation_steps or MAX_EPISODE_STEPS,
        "seed": args.seed,
    }


def _plain(v):
    """numpy scalars (from a sampler) as Python numbers, for YAML."""
    return v.item() if hasattr(v, "item") else v


def write_results(grid, setup: dict, out: Path, seconds: float) -> dict:
    from pneumatic_gym.rl.overrides import set_values

    df = grid.get_dataframe()
    df.to_csv(out / "trials.csv", index=False)
    errors = [str(e).strip().splitlines()[-1] for e in grid.errors]
    ok = [r for r in grid if r.metrics and METRIC in r.metrics and math.isfinite(r.metrics[METRIC])]
    if not ok:
        raise RuntimeError(f"no trial reported {METRIC}; errors: {errors}")
    best = min(ok, key=lambda r: (r.metrics[METRIC], str(r.path)))  # ties: the earlier trial
    values = {k: _plain(v) for k, v in best.config.items()}
    hp = set_values(load_hyperparams_file(setup["base"], setup["algo"], setup["env_id"]), values)
    if "n_envs" in setup["hp"]:
        hp["n_envs"] = setup["hp"]["n_envs"]
    summary = {
        "metric": METRIC,
        "mode": "min",
        "best_value": best.metrics[METRIC],
        "best_config": values,
        "best_metrics": {k: _plain(v) for k, v in best.metrics.items() if isinstance(v, (int, float))},
        "best_trial": str(best.path),
        "n_trials": len(grid),
        "n_errors": len(errors),
        "errors": errors,
        "seconds": seconds,
        "validation_seeds": [setup["val_seeds"][0], setup["val_seeds"][-1]],
        "search_file": setup["search_file"],
        "date": time.strftime("%Y-%m-%dT%H:%M:%S"),
    }
    atomic_write_text(out / "best.json", dump_json(summary))
    d = out / "best"
    d.mkdir(exist_ok=True)
    head = (
        f"# Best of {len(grid)} trials of python -m pneumatic_gym.rl.hpsearch ({Path(setup['search_file']).name}, "
        f"{summary['date']}):\n# {METRIC} = {summary['best_value']:.6g} on validation reset seeds "
        f"{setup['val_seeds'][0]}-{setup['val_seeds'][-1]} after "
        f"{best.metrics.get('timesteps', '?')} env steps; sampled: {values}\n"
        f"# total_timesteps is the base config's, not the search budget's. Train: python train.py --config "
        f"{d / (setup['algo'] + '.yml')}\n"
    )
    atomic_write_text(d / f"{setup['algo']}.yml", head + yaml.safe_dump({setup["env_id"]: hp}, sort_keys=False))
    print(
        f"best {METRIC} {summary['best_value']:.6g} ({len(grid)} trials, {len(errors)} errors, {seconds:.0f} s): "
        f"{values}\nwritten to {out}/ (best/{setup['algo']}.yml, best.json, trials.csv)",
        flush=True,
    )
    return summary


def main(argv=None) -> dict:
    args = cli.parse(Args, argv, description=__doc__)
    from pneumatic_gym.ray_backend import RayMissingError

    try:
        return search(args)
    except (RayMissingError, ConfigError, FileNotFoundError, FileExistsError, ValueError) as exc:
        raise SystemExit(f"pneumatic_gym.rl.hpsearch: error: {exc}") from None


if __name__ == "__main__":
    main(sys.argv[1:])
