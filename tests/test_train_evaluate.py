"""End-to-end smoke tests of train.py and evaluate.py with tiny budgets, in tmp_path only."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from pneumatic_gym.commands import evaluate
from pneumatic_gym.rl import train
from pneumatic_gym.rl.config import SMOKE_HYPERPARAMS, SMOKE_TRAIN_ARGS

REPO = Path(__file__).resolve().parent.parent
TINY = SMOKE_HYPERPARAMS
FAST = list(SMOKE_TRAIN_ARGS)


def _configs(tmp_path, algo, env_id="ServoPneumatic-v0", **override):
    d = tmp_path / "configs"
    d.mkdir(exist_ok=True)
    (d / f"{algo}.yml").write_text(yaml.safe_dump({env_id: {**TINY[algo], **override}}))
    return d


def test_train_resume_evaluate_ppo(tmp_path):
    cfg = _configs(tmp_path, "ppo")
    runs = tmp_path / "runs"
    train.main(["--algo", "ppo", "--config-dir", str(cfg), "--runs-dir", str(runs), "--name", "smoke", *FAST])
    run = runs / "smoke"
    for f in (
        "config.yaml",
        "model.zip",
        "vecnormalize.pkl",
        "checkpoints/last.zip",
        "checkpoints/state.json",
        "evaluations.csv",
        "best_model.zip",
    ):
        assert (run / f).exists(), f
    assert any((run / "tb").rglob("events.out.tfevents*"))
    resolved = yaml.safe_load((run / "config.yaml").read_text())
    assert resolved["hyperparams"]["n_steps"] == 64 and resolved["args"]["algo"] == "ppo"
    # resume (here: extend the finished run) continues the step count from the checkpoint
    train.main(["--resume", str(run), "--total-timesteps", "384", *FAST])
    assert json.loads((run / "checkpoints/state.json").read_text())["num_timesteps"] >= 384
    out = tmp_path / "bench"
    evaluate.main(
        [
            str(run),
            "--out",
            str(out),
            "--n-per-kind",
            "1",
            "--n-random-plants",
            "0",
            "--n-steps",
            "60",
            "--no-progress-bar",
        ]
    )
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary["agents"]) == {"pid", "smoke"}
    for agent in summary["agents"].values():
        assert {"rmse", "itae", "air_consumption_kg"} <= set(agent)
    assert (out / "scenarios.csv").exists() and (out / "comparison.png").exists()
    assert list(out.glob("trace_*.png"))


def test_train_sac_checkpoint_has_replay_buffer(tmp_path):
    cfg = _configs(tmp_path, "sac")
    runs = tmp_path / "runs"
    train.main(["--algo", "sac", "--config-dir", str(cfg), "--runs-dir", str(runs), "--name", "sac", *FAST])
    assert (runs / "sac/checkpoints/last_replay_buffer.pkl").exists()


def test_evaluate_pid_alone_without_shipped_policy(tmp_path, capsys):
    out = tmp_path / "bench"
    evaluate.main(
        [
            "--agents",
            "pid",
            "--env-id",
            "ServoPneumaticForce-v0",
            "--out",
            str(out),
            "--n-per-kind",
            "1",
            "--n-random-plants",
            "0",
            "--n-steps",
            "40",
            "--no-figures",
            "--no-progress-bar",
        ]
    )
    summary = json.loads((out / "summary.json").read_text())
    assert summary["env_id"] == "ServoPneumaticForce-v0" and list(summary["agents"]) == ["pid"]
    assert "| pid |" in capsys.readouterr().out


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["--algo", "dqn"], "--algo"),
        (["--env-id", "Nope-v0"], "--env-id"),
        (["--eval-episodes", "0"], "--eval-episodes"),
    ],
)
def test_train_rejects_bad_args(argv, needle, capsys):
    with pytest.raises(SystemExit):
        train.main(argv)
    assert needle in capsys.readouterr().err


def test_train_rejects_bad_config_and_run_folder(tmp_path):
    cfg = _configs(tmp_path, "ppo", n_stepz=8)
    with pytest.raises(SystemExit, match="n_stepz"):
        train.main(["--config-dir", str(cfg), "--runs-dir", str(tmp_path), *FAST])
    cfg = _configs(tmp_path, "ppo", total_timesteps=-5)
    with pytest.raises(SystemExit, match="total_timesteps"):
        train.main(["--config-dir", str(cfg), "--runs-dir", str(tmp_path), *FAST])
    with pytest.raises(SystemExit, match="not a run folder"):
        train.main(["--resume", str(tmp_path)])
    with pytest.raises(SystemExit, match="config.yaml"):
        evaluate.main([str(tmp_path), "--out", str(tmp_path / "o")])


@pytest.mark.slow
def test_killed_run_resumes_from_checkpoint(tmp_path):
    cfg = _configs(tmp_path, "ppo", total_timesteps=100_000)
    runs = tmp_path / "runs"
    cmd = [
        sys.executable,
        str(REPO / "train.py"),
        "--config-dir",
        str(cfg),
        "--runs-dir",
        str(runs),
        "--name",
        "k",
        "--eval-freq",
        "0",
        "--checkpoint-freq",
        "256",
        "--no-progress-bar",
    ]
    proc = subprocess.Popen(cmd, cwd=tmp_path, env={**os.environ, "PYTHONPATH": str(REPO)})
    state = runs / "k/checkpoints/state.json"
    deadline = time.time() + 120
    while not state.exists() and time.time() < deadline:
        time.sleep(0.5)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    from stable_baselines3 import PPO

    named = json.loads(state.read_text())["num_timesteps"]
    # the kill may land between the checkpoint's model file and state.json: resume from the newer
    done = max(named, PPO.load(str(runs / "k/checkpoints/last.zip"), device="cpu").num_timesteps)
    assert 0 < done < 100_000 and not (runs / "k/model.zip").exists()
    train.main(["--resume", str(runs / "k"), "--total-timesteps", str(done + 256), "--no-progress-bar"])
    assert json.loads(state.read_text())["num_timesteps"] == done + 256
    assert (runs / "k/model.zip").exists()


@pytest.mark.parametrize("env_id", ["ServoPneumatic-v0", "ServoPneumaticForce-v0"])
def test_evaluate_without_agents_uses_the_shipped_policies_of_the_task(tmp_path, env_id):
    from pneumatic_gym.control.baselines import available
    from pneumatic_gym.rl.loading import shipped_policies

    out = tmp_path / "bench"
    argv = [
        "--out",
        str(out),
        "--n-per-kind",
        "1",
        "--n-random-plants",
        "0",
        "--n-steps",
        "40",
        "--no-figures",
        "--no-progress-bar",
    ]
    evaluate.main(argv + (["--env-id", env_id] if env_id != "ServoPneumatic-v0" else []))
    summary = json.loads((out / "summary.json").read_text())
    of_task = {
        p.name
        for p in shipped_policies()
        if yaml.safe_load((p / "config.yaml").read_text())["args"]["env_id"] == env_id
    }
    assert summary["env_id"] == env_id
    tuned = [b.name for b in available(env_id)]  # every baseline with gains for the task, the PID first
    assert list(summary["agents"])[: len(tuned)] == tuned and tuned[0] == "pid"
    assert set(summary["agents"]) == set(tuned) | of_task
    if not of_task:
        assert any("no policy" in n for n in summary["notes"])


def test_evaluate_is_deterministic(tmp_path):
    """The same suite gives bit-identical numbers on a second run (issue: reliability)."""
    outs = []
    for k in range(2):
        out = tmp_path / f"run{k}"
        evaluate.main(
            [
                "--agents",
                "pid",
                "--out",
                str(out),
                "--n-per-kind",
                "1",
                "--n-random-plants",
                "1",
                "--n-steps",
                "60",
                "--no-figures",
                "--no-progress-bar",
            ]
        )
        outs.append(json.loads((out / "scenarios.json").read_text()))
    assert outs[0] == outs[1]


@pytest.mark.parametrize(
    "victim, needle",
    [
        ("checkpoints/last.zip", "cannot load the checkpoint"),
        ("checkpoints/state.json", "damaged checkpoint state"),
        ("model.zip", "model.zip"),
    ],
)
def test_corrupt_run_folder_gets_a_clear_error(tmp_path, victim, needle):
    cfg = _configs(tmp_path, "ppo")
    runs = tmp_path / "runs"
    train.main(["--config-dir", str(cfg), "--runs-dir", str(runs), "--name", "r", *FAST])
    target = runs / "r" / victim
    assert target.exists()
    target.write_bytes(target.read_bytes()[: max(1, target.stat().st_size // 3)])  # truncated write
    with pytest.raises(SystemExit, match=needle):
        if victim == "model.zip":
            evaluate.main(
                [
                    str(runs / "r"),
                    "--out",
                    str(tmp_path / "o"),
                    "--n-per-kind",
                    "1",
                    "--n-random-plants",
                    "0",
                    "--n-steps",
                    "20",
                    "--no-figures",
                    "--no-progress-bar",
                ]
            )
        else:
            train.main(["--resume", str(runs / "r"), "--total-timesteps", "512", "--no-progress-bar"])


def test_resume_of_a_finished_run_says_so_and_a_conflicting_algo_is_an_error(tmp_path, capsys):
    import csv

    cfg = _configs(tmp_path, "ppo")
    runs = tmp_path / "runs"
    train.main(["--algo", "ppo", "--config-dir", str(cfg), "--runs-dir", str(runs), "--name", "done", *FAST])
    run = runs / "done"
    rows = list(csv.DictReader((run / "evaluations.csv").open()))
    assert rows and all(0.0 <= float(r["wall_time_s"]) < 600.0 for r in rows)  # elapsed seconds, not Unix time
    stamp = (run / "model.zip").stat().st_mtime_ns
    capsys.readouterr()
    train.main(["--resume", str(run), "--no-progress-bar"])
    assert "already finished (256 of 256 steps)" in capsys.readouterr().out
    assert (run / "model.zip").stat().st_mtime_ns == stamp
    train.main(["--resume", str(run), "--algo", "ppo", "--no-progress-bar"])  # the run's own algo is fine
    with pytest.raises(SystemExit, match="conflicts"):
        train.main(["--resume", str(run), "--algo", "sac"])
