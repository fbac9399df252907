"""The ecosystem's own tools over the package: rl_zoo3 with pneumatic_gym/rl/configs/zoo/, Minari's DataCollector
and the controller export (pneumatic_gym/rl/minari_export.py). Skipped where the extras are not installed."""

import importlib.util
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml

REPO = Path(__file__).resolve().parent.parent


def test_zoo_config_has_a_section_per_registered_id_in_the_zoo_spelling():
    from pneumatic_gym.envs import ENV_IDS

    zoo = yaml.safe_load((REPO / "pneumatic_gym/rl/configs/zoo/ppo.yml").read_text())
    assert set(zoo) == set(ENV_IDS)
    for hp in zoo.values():
        assert isinstance(hp["n_timesteps"], int) and "total_timesteps" not in hp and "eval_env_kwargs" not in hp
        assert isinstance(hp["normalize"], str) and "nn." in hp["policy_kwargs"]  # the zoo evals these


def test_rl_zoo3_trains_with_the_zoo_config(tmp_path):
    if importlib.util.find_spec("rl_zoo3") is None:  # not imported here: it patches gym's TimeLimit globally
        pytest.skip("rl_zoo3 not installed")
    cmd = [
        sys.executable,
        "-m",
        "rl_zoo3.train",
        "--algo",
        "ppo",
        "--env",
        "ServoPneumatic-v0",
        "--gym-packages",
        "pneumatic_gym",
        "-conf",
        str(REPO / "pneumatic_gym/rl/configs/zoo/ppo.yml"),
        "-n",
        "64",
        "--hyperparams",
        "n_envs:2",
        "n_steps:32",
        "batch_size:64",
        "--eval-freq",
        "-1",
        "--device",
        "cpu",
        "-f",
        str(tmp_path / "logs"),
        "--seed",
        "0",
    ]
    res = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-3000:]
    assert list((tmp_path / "logs").rglob("ServoPneumatic-v0.zip"))


@pytest.fixture
def minari_home(tmp_path, monkeypatch):
    pytest.importorskip("minari")
    pytest.importorskip("jax")
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path / "datasets"))
    return tmp_path


@pytest.mark.filterwarnings("ignore::UserWarning")
@pytest.mark.parametrize("env_id", ["ServoPneumatic-v0", "ServoPneumaticForce-v0"])
def test_data_collector_records_infos_and_reloads(minari_home, env_id):
    import minari
    from minari import DataCollector

    env = DataCollector(gym.make(env_id, max_episode_steps=6), record_infos=True)
    for seed in (0, 1):
        env.reset(seed=seed)
        for _ in range(6):
            env.step(np.array([0.3, -0.3], np.float32))
    did = f"pneumatic_gym/test-{env_id.lower()}-v0"
    env.create_dataset(dataset_id=did, algorithm_name="constant", author="tests")
    ds = minari.load_dataset(did)
    assert ds.total_episodes == 2 and ds.total_steps == 12
    ep = next(ds.iterate_episodes())
    assert ep.observations.shape == (7, env.observation_space.shape[0])
    assert ep.infos["params"]["load_mass_kg"].shape == (7,) and ep.infos["x_m"].shape == (7,)
    rec = ds.recover_environment()
    assert rec.spec.id == env_id
    o_rec, _ = rec.reset(seed=0)
    assert np.array_equal(o_rec, ep.observations[0])


@pytest.mark.filterwarnings("ignore::UserWarning")
def test_export_of_a_benchmark_controller_names_plant_and_controller(minari_home):
    import json

    from pneumatic_gym.rl.minari_export import main

    ds = main(["--controller", "pid", "--episodes", "2", "--max-episode-steps", "15"])
    assert ds.total_episodes == 2 and ds.total_steps == 30
    meta = ds.storage.metadata
    plant, ctrl = json.loads(meta["plant"]), json.loads(meta["controller"])
    assert plant["env_id"] == "ServoPneumatic-v0" and plant["nominal_params"]["stroke_m"] > 0
    assert ctrl["name"] == "pid" and ctrl["gains"] and "pid" in meta["algorithm_name"]
    acts = next(ds.iterate_episodes()).actions
    assert np.abs(acts).max() > 0  # the controller acted


@pytest.mark.filterwarnings("ignore::UserWarning")
def test_export_refuses_an_existing_dataset_before_recording(minari_home, monkeypatch):
    from pneumatic_gym.rl import minari_export

    minari_export.main(["--controller", "pid", "--episodes", "1", "--max-episode-steps", "5"])
    recorded = []
    real_make = minari_export.gym.make
    monkeypatch.setattr(minari_export.gym, "make", lambda *a, **k: recorded.append(a) or real_make(*a, **k))
    with pytest.raises(FileExistsError, match="pneumatic_gym/position/pid-v0.*exists"):
        minari_export.export("pid", episodes=1, max_episode_steps=5)
    assert recorded == []  # refused before a single episode was recorded
