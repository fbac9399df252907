"""The engine (pneumatic_gym/ray_backend.py): ordered outcomes, failures reported, Ray optional."""

import builtins
import os

import pytest

from pneumatic_gym import ray_backend
from pneumatic_gym.commands import evaluate
from pneumatic_gym.ray_backend import Engine, RayMissingError
from pneumatic_gym.rl import train


def _square(x):
    if x == 3:
        raise ValueError("three is bad")
    return x * x


def test_in_process_engine_keeps_order_and_reports_failures():
    logs = []
    outs = Engine(log=logs.append).map(_square, [1, 2, 3, 4], desc="sq")
    assert [o.value for o in outs if o.ok] == [1, 4, 16]
    assert not outs[2].ok and outs[2].error == "ValueError: three is bad" and "Traceback" in outs[2].detail
    assert len(logs) == 4 and logs[2].startswith("[sq 3/4] 3: FAILED")


def test_ray_engine_survives_an_exception_and_a_killed_worker():
    ray = pytest.importorskip("ray")
    if not ray.is_initialized():
        ray.init(num_cpus=2, include_dashboard=False)

    def work(x):  # nested: pickled by value, so the worker need not import this test module
        if x == 1:
            os._exit(1)  # the worker process dies, as under a kill -9
        if x == 2:
            raise RuntimeError("boom")
        return x + 10

    outs = Engine(use_ray=True, log=lambda s: None).map(work, [0, 1, 2, 3])
    assert [o.ok for o in outs] == [True, False, False, True]
    assert outs[0].value == 10 and outs[3].value == 13
    assert "boom" in outs[2].error
    assert outs[1].error  # a dead worker is reported, the others went on


@pytest.fixture
def no_ray(monkeypatch):
    real = builtins.__import__

    def fake(name, globals=None, *a, **k):
        # only the project's imports fail: Ray's own threads (if an instance is up) keep theirs
        mine = str((globals or {}).get("__name__", "")).split(".")[0] in (
            "pneumatic_gym",
            "studies",
            "train",
            "evaluate",
        )
        if mine and (name == "ray" or name.startswith("ray.") or name == "optuna"):
            raise ImportError(f"No module named {name!r}")
        return real(name, globals, *a, **k)

    monkeypatch.setattr(builtins, "__import__", fake)


def test_without_ray_the_flags_say_how_to_get_it(no_ray, tmp_path):
    with pytest.raises(RayMissingError, match=r"pip install \"pneumatic_gym\[ray\]\""):
        ray_backend.require_ray()
    with pytest.raises(RayMissingError, match="hyperparameter search needs Ray"):
        ray_backend.require_tune()
    with pytest.raises(SystemExit, match=r"pneumatic_gym\[ray\]"):
        train.main(["--seeds", "0,1", "--ray", "--runs-dir", str(tmp_path)])
    with pytest.raises(SystemExit, match=r"pneumatic_gym\[ray\]"):
        evaluate.main(["--agents", "pid", "--grid", "load_mass_kg=0:1:2", "--ray", "--out", str(tmp_path / "map")])
    # and the in-process paths still work
    assert Engine().map(_square, [2])[0].value == 4


def test_address_without_a_cluster_is_a_clear_error(monkeypatch, tmp_path):
    class NoCluster:  # what ray.init(address=...) does when nothing listens there
        @staticmethod
        def is_initialized():
            return False

        @staticmethod
        def init(**kw):
            raise ConnectionError("Could not find any running Ray instance.")

    monkeypatch.setattr(ray_backend, "require_ray", lambda what="--ray": NoCluster)
    with pytest.raises(SystemExit, match="--address auto: no Ray cluster.*ray start --head"):
        evaluate.main(
            ["--agents", "pid", "--grid", "load_mass_kg=0:1:2", "--address", "auto", "--out", str(tmp_path / "map2")]
        )
