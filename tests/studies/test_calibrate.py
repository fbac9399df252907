"""studies/calibrate.py on the parallel engine: same objective values, archive kept in the driver."""

import numpy as np
import pytest

from pneumatic_gym.ray_backend import Engine, ObjectiveMap
from studies import calibrate
from studies import space as S


def test_objective_map_equals_the_serial_evaluator():
    rng = np.random.default_rng(0)
    us = rng.uniform(size=(2, len(S.SPACE)))
    serial = calibrate.Evaluator()
    want = [serial(u) for u in us]
    par = calibrate.Evaluator()
    got = ObjectiveMap(calibrate.candidate_objective, Engine(log=lambda s: None), par.record)(None, us)
    assert got == want and par.obj == serial.obj
    assert all((a == b).all() for a, b in zip(par.dist, serial.dist))


def test_calibration_generation_on_local_ray(tmp_path):
    ray = pytest.importorskip("ray")
    if not ray.is_initialized():
        ray.init(num_cpus=2, include_dashboard=False)
    out = tmp_path / "cal"
    assert (
        calibrate.main(
            ["--ray", "--maxiter", "1", "--popsize", "1", "--polish-rounds", "0", "--no-preset", "--out", str(out)]
        )
        == 0
    )
    arc = np.load(out / "archive.npz")
    n = len(S.SPACE)  # popsize 1: n candidates per generation, the initial one and one more
    assert len(arc["obj"]) == 2 * n and np.isfinite(arc["obj"]).all()
    k = int(np.argmin(arc["obj"]))
    assert calibrate.candidate_objective(arc["u"][k])[0] == arc["obj"][k]  # worker = driver, bit for bit
    assert (out / "tradeoff.md").exists() and (out / "report.json").exists()
