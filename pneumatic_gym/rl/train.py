"""Train PPO or SAC (Stable-Baselines3) on a pneumatic_gym task.

    python train.py --algo ppo --env-id ServoPneumatic-v0 --name ppo_pos
    python train.py --resume runs/ppo_pos          # continue a killed run from its checkpoint
    python train.py --algo ppo --seeds 0,1,2,3 --set learning_rate=1e-4,3e-4 --ray   # a sweep (pneumatic_gym/rl/sweep.py)
    python train.py --nominal-params runs/ident/params.json   # randomize around an identified rig
    python train.py --nominal-params runs/ident/params.json --randomization runs/ident/randomization.json

Hyperparameters come from pneumatic_gym/rl/configs/<algo>.yml (section = env id); the run folder
runs/<name>/ receives the resolved config, checkpoints, TensorBoard logs, the model and its
VecNormalize statistics. Library code: pneumatic_gym/rl/training.py.
"""

from __future__ import annotations

import os
import shutil
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path

from pneumatic_gym import cli
from pneumatic_gym.envs import ENV_IDS
from pneumatic_gym.rl.config import ALGOS, CONFIG_DIR, ConfigError, load_hyperparams, load_hyperparams_file, validate
from pneumatic_gym.runs import OutputFolderError, make_run_dir

LOWER_BOUNDS = {
    "eval_freq": 0,
    "checkpoint_freq": 0,
    "seed": 0,  # numpy's and torch's seeds are non-negative
    "eval_episodes": 1,
    "torch_threads": 1,
    "total_timesteps": 1,
    "n_envs": 1,
    "workers": 1,
    "suite_steps": 0,  # 0: no suite scores
}
"""The least valid value of each integer option."""


@dataclass
class Args:
    """Train PPO or SAC on a pneumatic_gym task; writes runs/<name>/."""

    algo: str | None = None
    """RL algorithm: ppo or sac (default ppo; with --resume it must match the run's, or be left out)"""
    env_id: str = "ServoPneumatic-v0"
    """task: ServoPneumatic-v0 (position) or ServoPneumaticForce-v0 (force)"""
    name: str | None = None
    """run folder name under --runs-dir (default <env>__<algo>__<seed>__<unix time>)"""
    runs_dir: str = "runs"
    """parent folder of run folders"""
    resume: str | None = None
    """run folder to continue from its last checkpoint (its saved config is used)"""
    seed: int = 1
    """seed of the training envs, the networks and the evaluation envs (+10000)"""
    total_timesteps: int | None = None
    """override of the config's total_timesteps [env steps, summed over envs]"""
    n_envs: int | None = None
    """override of the config's n_envs"""
    config_dir: str | None = None
    """folder with <algo>.yml hyperparameter files (default: the configs shipped with the package, pneumatic_gym/rl/configs)"""
    eval_freq: int = 50_000
    """periodic evaluation every this many env steps (0 = never)"""
    eval_episodes: int = 4
    """episodes per periodic evaluation"""
    checkpoint_freq: int = 50_000
    """atomic checkpoint every this many env steps (0 = only at the end)"""
    torch_threads: int = 1
    """torch CPU threads (1: one core per training process; the env batch runs serially)"""
    progress_bar: bool = True
    """show a progress bar"""
    config: str | None = None
    """hyperparameter file in the pneumatic_gym/rl/configs/<algo>.yml format (section = env id), e.g. the best config of python -m pneumatic_gym.rl.hpsearch; replaces --config-dir"""
    set: tuple[str, ...] = ()
    """override a config field, key=value (dotted keys reach into mappings: env_kwargs.air_weight=0.1); several comma-separated values make a sweep"""
    seeds: str | None = None
    """sweep: comma-separated seeds (e.g. 0,1,2,3); one trial per seed and --set combination, each the run train.py makes alone, in runs/<name>/"""
    ray: bool = False
    """run a sweep's trials as Ray tasks on an embedded local Ray instance (pip install pneumatic_gym[ray])"""
    address: str | None = None
    """Ray cluster for a sweep (auto, or HEAD:6379 of ray start --head); implies --ray"""
    workers: int | None = None
    """CPUs of the local Ray instance, i.e. trials at once (default: all cores)"""
    suite_steps: int | None = None
    """sweep: control steps per benchmark-suite scenario when scoring each trial (default: the episode length; 0 = no suite scores)"""
    nominal_params: str | None = None
    """ActuatorParams JSON (e.g. from python -m pneumatic_gym.identify fit) as the envs' nominal plant; the
    domain randomization draws around it (config key: env_kwargs.nominal_params, a dict or a JSON path)"""
    randomization: str | None = None
    """RandomizationRanges JSON (e.g. the randomization.json of python -m pneumatic_gym.identify fit: ranges from
    the fit's sigmas) as the envs' domain-randomization ranges; fields it leaves out keep their defaults
    (config key: env_kwargs.ranges, a dict or a JSON path)"""

    def __post_init__(self):
        if self.algo is not None and self.algo not in ALGOS:
            raise ValueError(f"--algo {self.algo!r}: valid {list(ALGOS)}")
        if self.env_id not in ENV_IDS:
            raise ValueError(f"--env-id {self.env_id!r}: valid {list(ENV_IDS)}")
        for key, least in LOWER_BOUNDS.items():  # None: the config's value
            v = getattr(self, key)
            if v is not None and v < least:
                raise ValueError(f"--{key.replace('_', '-')} = {v}: must be >= {least}")
        if self.name is not None and (not self.name or os.sep in self.name or self.name.startswith(".")):
            raise ValueError(f"--name {self.name!r}: must be a plain folder name")
        from pneumatic_gym.rl.overrides import parse_seeds, parse_set

        parse_set(self.set)  # ValueError names the bad item
        if self.seeds is not None:
            seeds = parse_seeds(self.seeds)
            if len(set(seeds)) != len(seeds):
                raise ValueError(f"--seeds {self.seeds!r}: a seed is repeated")
        if self.resume and (self.set or self.seeds or self.config):
            raise ValueError(
                "--resume continues a run or sweep with its saved config: leave out --set, --seeds and --config"
            )


SWEEP_ARGS = {
    "config": None,
    "set": (),
    "seeds": None,
    "ray": False,
    "address": None,
    "workers": None,
    "suite_steps": None,
}
"""The sweep's own fields: a trial runs with them reset to these defaults."""
RECORDED_WHEN_SET = {**SWEEP_ARGS, "nominal_params": None, "randomization": None}
"""Fields a run's config.yaml records only when set (so a plain run's config is what it always was)."""


def is_sweep(args: Args) -> bool:
    """Several trials (--seeds, a multi-valued --set) or trials on Ray, or --resume of a sweep folder."""
    from pneumatic_gym.rl.overrides import parse_set
    from pneumatic_gym.rl.sweep import SWEEP_FILE

    if args.resume:
        return (Path(args.resume) / SWEEP_FILE).exists()
    return (
        args.seeds is not None
        or args.ray
        or args.address is not None
        or any(len(v) > 1 for v in parse_set(args.set).values())
    )


def stored_args(args: Args) -> dict:
    """The CLI args a run's config.yaml records (the sweep-only fields only when set)."""
    out = {k: v for k, v in asdict(args).items() if k not in RECORDED_WHEN_SET or v != RECORDED_WHEN_SET[k]}
    if "set" in out:
        out["set"] = list(out["set"])
    return out


def env_files(hp: dict, config_dir: Path) -> None:
    """JSON paths in env_kwargs.nominal_params and env_kwargs.ranges (and eval_env_kwargs; relative
    to the working folder, else to the config folder) -> the values themselves, validated, so the
    run's config.yaml records them. A preset name (nominal_params "paper" or "rig", ranges
    "default" or "rig", as the env takes them) is resolved to its values too: a later edit of the
    preset does not change what a recorded run trained on."""
    from pneumatic_gym import ActuatorParams
    from pneumatic_gym.envs.randomization import RANGE_PROFILES, load_ranges, ranges_to_dict
    from pneumatic_gym.params import preset_names

    loaders = {
        "nominal_params": lambda p: ActuatorParams.load(p).to_dict(),
        "ranges": lambda p: ranges_to_dict(load_ranges(p)),
    }
    named = {
        "nominal_params": (preset_names(), lambda n: ActuatorParams.preset(n).to_dict()),
        "ranges": (tuple(RANGE_PROFILES), lambda n: ranges_to_dict(RANGE_PROFILES[n]())),
    }
    for key in ("env_kwargs", "eval_env_kwargs"):
        kw = hp.get(key) or {}
        for name, load in loaders.items():
            path = kw.get(name)
            if isinstance(path, str) and path in named[name][0] and not Path(path).exists():
                hp[key] = kw = {**kw, name: named[name][1](path)}
            elif isinstance(path, str):
                full = Path(path) if Path(path).exists() else config_dir / path
                if not full.exists():
                    raise FileNotFoundError(f"{key}.{name} = {path!r}: no such file")
                try:
                    kw = {**kw, name: load(full)}
                except ValueError as exc:
                    raise ValueError(f"{key}.{name}: {exc}") from None
                hp[key] = kw


def resolve(args: Args) -> tuple[dict, Path, bool]:
    """(resolved config, run folder, resuming?)."""
    from pneumatic_gym.provenance import FINGERPRINT_KEY, simulator_fingerprint
    from pneumatic_gym.rl.training import read_config, versions

    if args.resume:
        run = Path(args.resume)
        cfg = read_config(run)
        if args.algo is not None and args.algo != cfg["args"]["algo"]:
            raise ValueError(
                f"--algo {args.algo} conflicts with {run}, a {cfg['args']['algo']} run: leave --algo "
                "out to resume it, or start a new run"
            )
        if args.total_timesteps is not None:  # allow extending a finished run
            cfg["hyperparams"]["total_timesteps"] = args.total_timesteps
        return cfg, run, True
    from pneumatic_gym.rl.overrides import apply, single_values

    args.algo = args.algo or "ppo"
    if args.config:
        hp = load_hyperparams_file(args.config, args.algo, args.env_id)
    else:
        hp = load_hyperparams(args.algo, args.env_id, args.config_dir or CONFIG_DIR)
    if args.set:
        hp = apply(hp, single_values(args.set))
        validate(hp, args.algo, where="--set")
    for key in ("total_timesteps", "n_envs"):
        if getattr(args, key) is not None:
            hp[key] = getattr(args, key)
    if args.nominal_params is not None:
        hp["env_kwargs"] = {**(hp.get("env_kwargs") or {}), "nominal_params": args.nominal_params}
    if args.randomization is not None:
        hp["env_kwargs"] = {**(hp.get("env_kwargs") or {}), "ranges": args.randomization}
    env_files(hp, Path(args.config).parent if args.config else Path(args.config_dir or CONFIG_DIR))
    validate(hp, args.algo, where="CLI overrides")
    if hp.get("residual"):
        from pneumatic_gym.rl.residual import freeze_base

        hp["residual"] = freeze_base(hp["residual"], args.env_id)
    check_env_kwargs(args.env_id, hp)
    name = args.name or f"{args.env_id}__{args.algo}__{args.seed}__{int(time.time())}"
    run = Path(args.runs_dir) / name
    if run.exists():  # the early, friendly check; _train's exclusive mkdir is the one that counts
        raise FileExistsError(f"{run} exists; {_resume_hint(run)}")
    cfg = {
        "args": {**stored_args(args), "name": name},
        "hyperparams": hp,
        "versions": versions(),
        FINGERPRINT_KEY: simulator_fingerprint(),
        "created": time.strftime("%Y-%m-%dT%H:%M:%S"),
    }
    return cfg, run, False


def _resume_hint(run: Path) -> str:
    if (run / "config.yaml").exists():
        return f"pass --resume {run} to continue it or choose another --name"
    return "choose another --name (it is not a run folder train.py can resume)"


def check_env_kwargs(env_id: str, hp: dict) -> None:
    """Build one training and one evaluation env from the config before anything is written, so
    a bad env option (``--set env_kwargs.control_dt_s=-1``) is a clean error, not a run folder
    left behind."""
    import gymnasium as gym

    import pneumatic_gym  # noqa: F401  (registers the ids)

    train_kw = dict(hp.get("env_kwargs") or {})
    for where, kw in (("env_kwargs", train_kw), ("eval_env_kwargs", {**train_kw, **(hp.get("eval_env_kwargs") or {})})):
        try:
            gym.make(env_id, **kw).close()
        except (TypeError, ValueError) as exc:
            raise ValueError(f"{where}: {exc}") from None


def run(args: Args) -> Path:
    """One training run per ``args`` (what ``python train.py`` does); returns the model path.
    Raises instead of exiting, so a sweep trial (pneumatic_gym/rl/sweep.py) reports its error."""
    return _train(args, *resolve(args))


def _train(args: Args, cfg: dict, run_dir: Path, resuming: bool) -> Path:
    from pneumatic_gym.rl.training import EVAL_FILE, steps_done, write_config

    if not resuming:
        make_run_dir(run_dir, _resume_hint(run_dir))  # exclusive: of two runs with one --name, one fails here
        try:
            write_config(run_dir, cfg)
            return _learn(args, cfg, run_dir, resuming)
        except BaseException:
            if steps_done(run_dir) is None and not (run_dir / EVAL_FILE).exists():  # a failed start: free the name
                shutil.rmtree(run_dir, ignore_errors=True)
            raise
    return _learn(args, cfg, run_dir, resuming)


def _learn(args: Args, cfg: dict, run_dir: Path, resuming: bool) -> Path:
    from pneumatic_gym.rl.training import steps_done, train

    done, total = steps_done(run_dir) if resuming else None, int(cfg["hyperparams"]["total_timesteps"])
    if done is not None and done >= total and (run_dir / "model.zip").exists():
        print(
            f"train.py: {run_dir} is already finished ({done} of {total} steps); nothing to do. "
            f"Pass --total-timesteps N > {done} to extend it."
        )
        return run_dir / "model.zip"
    path = train(cfg, run_dir, resume=resuming, progress_bar=cfg["args"]["progress_bar"] and args.progress_bar)
    _learning_curve(run_dir)
    print(f"model: {path}\nnormalizer: {run_dir / 'vecnormalize.pkl'}\nconfig: {run_dir / 'config.yaml'}")
    return path


def _learning_curve(run_dir: Path) -> None:
    """learning_curve.png of a single run (a sweep draws its own over the seeds)."""
    from pneumatic_gym.rl.sweep import learning_curve_figure, read_evaluations

    evals = read_evaluations(run_dir)
    if evals:
        learning_curve_figure(
            [{"status": "ok", "config": run_dir.name, "evaluations": evals}], run_dir / "learning_curve.png"
        )


def main(argv=None) -> Path:
    """The CLI: one run, or a sweep (returns the sweep folder) when --seeds, --ray or a
    multi-valued --set ask for several trials."""
    args = cli.parse(Args, argv, description=__doc__)
    from pneumatic_gym.ray_backend import RayMissingError
    from pneumatic_gym.rl.training import RunFolderError, TrainingInterrupted

    if is_sweep(args):
        from pneumatic_gym.rl.sweep import SweepFailed, run_sweep

        try:
            return run_sweep(args)
        except (RayMissingError, ConfigError, FileNotFoundError, FileExistsError, ValueError, SweepFailed) as exc:
            raise SystemExit(f"train.py: error: {exc}") from None
    try:
        cfg, run_dir, resuming = resolve(args)
    except (ConfigError, FileNotFoundError, FileExistsError, ValueError) as exc:
        raise SystemExit(f"train.py: error: {exc}") from None
    try:
        return _train(args, cfg, run_dir, resuming)
    except (RunFolderError, FileExistsError, OutputFolderError) as exc:
        raise SystemExit(f"train.py: error: {exc}") from None
    except TrainingInterrupted as exc:
        print(f"train.py: {exc}", file=sys.stderr)
        raise SystemExit(130) from None  # the shell's code for a run ended by Ctrl-C


if __name__ == "__main__":
    main()
