"""train.py's run folders lose nothing and mix nothing: one owner per name (real concurrent
processes), a failed start leaves no folder, a resume repeats no evaluation row, Ctrl-C saves a
checkpoint, and the budget, batch size and learning curve are what the user asked for or said."""

from __future__ import annotations

import csv
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from pneumatic_gym.rl import train
from pneumatic_gym.rl.config import SMOKE_HYPERPARAMS, SMOKE_TRAIN_ARGS, ConfigError, validate

REPO = Path(__file__).resolve().parents[2]
FAST = list(SMOKE_TRAIN_ARGS)


def _configs(tmp_path: Path, **override) -> Path:
    d = tmp_path / "configs"
    d.mkdir(exist_ok=True)
    (d / "ppo.yml").write_text(yaml.safe_dump({"ServoPneumatic-v0": {**SMOKE_HYPERPARAMS["ppo"], **override}}))
    return d


def _cmd(cfg: Path, runs: Path, *extra: str) -> list[str]:
    return [sys.executable, str(REPO / "train.py"), "--config-dir", str(cfg), "--runs-dir", str(runs), *extra]


def _env() -> dict:
    return {**os.environ, "PYTHONPATH": str(REPO)}


def _eval_steps(run: Path) -> list[int]:
    with (run / "evaluations.csv").open() as fh:
        return [int(r["timesteps"]) for r in csv.DictReader(fh)]


def test_two_runs_with_one_name_at_once_one_owns_the_folder(tmp_path):
    cfg, runs = _configs(tmp_path), tmp_path / "runs"
    procs = [
        subprocess.Popen(
            _cmd(cfg, runs, "--name", "same", "--seed", str(seed), *FAST),
            cwd=tmp_path,
            env=_env(),
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for seed in (1, 2)
    ]
    outs = [(p.wait(timeout=600), *p.communicate()) for p in procs]
    codes = [rc for rc, _, _ in outs]
    assert sorted(codes) == [0, 1], outs
    winner = 1 if codes[0] == 0 else 2
    loser_err = outs[codes.index(1)][2]
    assert "exists" in loser_err and "Traceback" not in loser_err
    run = runs / "same"
    cfg_saved = yaml.safe_load((run / "config.yaml").read_text())
    assert cfg_saved["args"]["seed"] == winner  # the folder is the winner's alone
    steps = _eval_steps(run)
    assert steps == sorted(set(steps))  # one run's evaluation rows, none twice


@pytest.mark.parametrize(
    "extra, needle",
    [
        (["--set", "env_kwargs.control_dt_s=-1"], "control_dt_s"),
        (["--seed", "-1"], "--seed = -1: must be >= 0"),
    ],
)
def test_a_failed_start_leaves_no_folder_and_frees_the_name(tmp_path, capsys, extra, needle):
    cfg, runs = _configs(tmp_path), tmp_path / "runs"
    with pytest.raises(SystemExit) as exc:
        train.main(["--config-dir", str(cfg), "--runs-dir", str(runs), "--name", "x", *extra, *FAST])
    assert needle in str(exc.value) + capsys.readouterr().err
    assert not (runs / "x").exists()
    train.main(["--config-dir", str(cfg), "--runs-dir", str(runs), "--name", "x", *FAST])
    assert (runs / "x" / "model.zip").exists()


def test_a_start_that_fails_inside_training_frees_the_name(tmp_path, monkeypatch):
    from pneumatic_gym.rl import training

    def broken(*args, **kwargs):
        raise RuntimeError("the first rollout failed")

    monkeypatch.setattr(training, "make_vec_env", broken)
    cfg, runs = _configs(tmp_path), tmp_path / "runs"
    with pytest.raises(RuntimeError, match="first rollout"):
        train.main(["--config-dir", str(cfg), "--runs-dir", str(runs), "--name", "y", *FAST])
    assert not (runs / "y").exists()


def test_resume_does_not_repeat_evaluation_rows(tmp_path):
    """A run killed after evaluations newer than its last checkpoint: the resumed run makes
    those evaluations again and the file holds each step once."""
    cfg, runs = _configs(tmp_path), tmp_path / "runs"
    argv = ["--config-dir", str(cfg), "--runs-dir", str(runs), "--name", "r", "--eval-freq", "128"]
    argv += ["--eval-episodes", "1", "--checkpoint-freq", "100000", "--no-progress-bar"]
    train.main(argv)  # 256 steps: evaluations at 128 and 256, the final checkpoint at 256
    run = runs / "r"
    saved = tmp_path / "checkpoint_at_256"
    shutil.copytree(run / "checkpoints", saved)
    train.main(["--resume", str(run), "--total-timesteps", "512", "--no-progress-bar"])
    assert _eval_steps(run) == [128, 256, 384, 512]
    # "killed" after the evaluations at 384 and 512 but before a checkpoint: the old checkpoint is the newest
    shutil.rmtree(run / "checkpoints")
    shutil.copytree(saved, run / "checkpoints")
    (run / "model.zip").unlink()
    train.main(["--resume", str(run), "--total-timesteps", "512", "--no-progress-bar"])
    assert _eval_steps(run) == [128, 256, 384, 512]


@pytest.mark.slow
def test_ctrl_c_saves_a_checkpoint_and_the_run_resumes(tmp_path):
    cfg, runs = _configs(tmp_path, total_timesteps=1_000_000), tmp_path / "runs"
    cmd = _cmd(cfg, runs, "--name", "c", "--eval-freq", "128", "--eval-episodes", "1")
    cmd += ["--checkpoint-freq", "0", "--no-progress-bar"]  # no periodic checkpoint: only Ctrl-C's
    proc = subprocess.Popen(cmd, cwd=tmp_path, env=_env(), stderr=subprocess.PIPE, text=True)
    evals = runs / "c" / "evaluations.csv"
    deadline = time.time() + 300
    while not evals.exists() and time.time() < deadline and proc.poll() is None:
        time.sleep(0.2)
    assert evals.exists(), "the run never evaluated"
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 130, err
    assert "checkpoint saved" in err and "Traceback" not in err
    state = json.loads((runs / "c" / "checkpoints" / "state.json").read_text())
    assert 0 < state["num_timesteps"] < 1_000_000 and not (runs / "c" / "model.zip").exists()
    done = state["num_timesteps"]
    train.main(["--resume", str(runs / "c"), "--total-timesteps", str(done + 128), "--no-progress-bar"])
    assert (runs / "c" / "model.zip").exists()


def test_ppo_budget_rounding_is_said_and_a_single_run_draws_its_learning_curve(tmp_path, capsys):
    cfg, runs = _configs(tmp_path), tmp_path / "runs"  # a rollout: n_steps 64 x n_envs 2 = 128 env steps
    train.main(["--config-dir", str(cfg), "--runs-dir", str(runs), "--name", "b", "--total-timesteps", "200", *FAST])
    err = capsys.readouterr().err
    assert "a budget of 200 trains 256" in err
    assert (runs / "b" / "learning_curve.png").exists()


def test_batch_size_above_the_rollout_is_refused():
    hp = {**SMOKE_HYPERPARAMS["ppo"], "n_envs": 8, "n_steps": 256, "batch_size": 4096}
    with pytest.raises(ConfigError, match="batch_size = 4096 exceeds a rollout of n_steps x n_envs = 2048"):
        validate(hp, "ppo")
    validate({**hp, "batch_size": 2048}, "ppo")  # a whole rollout per mini-batch is fine
