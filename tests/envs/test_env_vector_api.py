"""The native batched env against Gymnasium's own SyncVectorEnv: info layout key by key,
the 1.x attribute API (get_attr / set_attr / call) and render()."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv

N, T = 3, 4  # sub-envs, time limit (short: the rollout crosses autoresets)


def assert_same_info(a, b, where):
    assert set(a) == set(b), (where, set(a) ^ set(b))
    for k in a:
        if isinstance(a[k], dict):
            assert_same_info(a[k], b[k], f"{where}.{k}")
            continue
        x, y = a[k], b[k]
        assert isinstance(y, np.ndarray) and x.dtype == y.dtype and x.shape == y.shape, (where, k, x, y)
        if x.dtype == object:
            for u, v in zip(x, y):
                assert (u is None and v is None) or np.array_equal(np.asarray(u), np.asarray(v)), (where, k)
        else:
            assert np.array_equal(x, y), (where, k, x, y)


@pytest.mark.parametrize("mode", ["NextStep", "SameStep"])
def test_info_layout_identical_to_sync_vector_env(env_id, mode):
    native = gym.make_vec(env_id, num_envs=N, max_episode_steps=T, autoreset_mode=mode)
    sync = SyncVectorEnv([lambda: gym.make(env_id, max_episode_steps=T) for _ in range(N)], autoreset_mode=mode)
    (o1, i1), (o2, i2) = native.reset(seed=3), sync.reset(seed=3)
    assert np.array_equal(o1, o2)
    assert_same_info(i1, i2, "reset")
    acts = np.random.default_rng(0).uniform(-1, 1, (2 * T + 2, N, 2)).astype(np.float32)
    seen_final = False
    for k, a in enumerate(acts):
        r1, r2 = native.step(a), sync.step(a)
        for x, y in zip(r1[:4], r2[:4]):
            assert np.array_equal(x, y) and x.dtype == y.dtype, k
        assert_same_info(r1[4], r2[4], f"step {k}")
        seen_final |= "final_info" in r1[4]
    assert seen_final == (mode == "SameStep")
    assert "final_info_list" not in r1[4]


def test_get_attr_is_per_sub_env_and_matches_sync():
    native = gym.make_vec("ServoPneumatic-v0", num_envs=N)
    sync = SyncVectorEnv([lambda: gym.make("ServoPneumatic-v0") for _ in range(N)])
    native.reset(seed=1), sync.reset(seed=1)
    for name in (
        "params",
        "nominal_params",
        "control_dt_s",
        "obs_layout",
        "action_space",
        "observation_space",
        "render_mode",
        "reward_terms",
    ):
        a, b = native.get_attr(name), sync.get_attr(name)
        assert isinstance(a, tuple) and len(a) == N and a == b, name
    assert len({p.load_mass_kg for p in native.get_attr("params")}) == N  # each its own draw
    with pytest.raises(AttributeError):
        native.get_attr("no_such_attribute")


def test_set_attr_stores_new_attributes_per_env_and_refuses_shared_ones():
    venv = gym.make_vec("ServoPneumatic-v0", num_envs=N)
    venv.set_attr("curriculum_level", [0, 1, 2])
    assert venv.get_attr("curriculum_level") == (0, 1, 2)
    venv.set_attr("curriculum_level", 5)
    assert venv.get_attr("curriculum_level") == (5, 5, 5)
    for name in ("nominal_params", "params", "control_dt_s", "action_space"):
        with pytest.raises(ValueError, match="cannot set"):
            venv.set_attr(name, None)
    with pytest.raises(ValueError):
        venv.set_attr("curriculum_level", [1, 2])


def test_call_resets_each_sub_env_like_single_envs():
    venv = gym.make_vec("ServoPneumatic-v0", num_envs=N)
    out = venv.call("reset", seed=7)
    single_obs, single_info = gym.make("ServoPneumatic-v0").reset(seed=7)
    assert len(out) == N and all(np.array_equal(o, single_obs) for o, _ in out)
    assert out[0][1]["params"] == single_info["params"]
    assert venv.call("control_dt_s") == (1e-3,) * N
    with pytest.raises(ValueError):
        venv.call("step", np.zeros(2))


def test_render_first_env_or_the_ones_asked_for():
    venv = gym.make_vec("ServoPneumaticForce-v0", num_envs=N, render_mode="rgb_array")
    assert venv.render() == (None,)  # nothing to draw before the first reset
    venv.reset(seed=0)
    (f0,) = venv.render()
    assert f0.dtype == np.uint8 and f0.ndim == 3 and f0.shape[2] == 3
    for _ in range(30):
        venv.step(np.full((N, 2), 0.8, np.float32))
    (f1,) = venv.render()
    assert f1.shape == f0.shape and not np.array_equal(f0, f1)
    two = gym.make_vec("ServoPneumaticForce-v0", num_envs=N, render_mode="rgb_array", render_envs=(0, 2))
    two.reset(seed=0)
    frames = two.render()
    assert len(frames) == 2 and np.array_equal(frames[0], f0) and not np.array_equal(frames[1], f0)
    with pytest.raises(ValueError, match="not rendered"):
        two.call("render")  # sub-env 1 keeps no trace
    # one frame per step plays in real time, as the single env's and SyncVectorEnv's metadata say
    single = gym.make("ServoPneumaticForce-v0", render_mode="rgb_array")
    assert venv.metadata["render_fps"] == pytest.approx(1.0 / venv.control_dt_s) == single.metadata["render_fps"]
    sync = SyncVectorEnv([lambda: gym.make("ServoPneumaticForce-v0", render_mode="rgb_array")])
    assert sync.metadata["render_fps"] == venv.metadata["render_fps"]
    with pytest.raises(ValueError):
        gym.make_vec("ServoPneumatic-v0", num_envs=2, render_mode="human")
    venv.close()
    two.close()


def _pair(env_id, mode, n=N, t=5):
    native = gym.make_vec(env_id, num_envs=n, max_episode_steps=t, autoreset_mode=mode)
    sync = SyncVectorEnv([lambda: gym.make(env_id, max_episode_steps=t) for _ in range(n)], autoreset_mode=mode)
    return native, sync


def _same_reset(native, sync, where, **kw):
    (o1, i1), (o2, i2) = native.reset(**kw), sync.reset(**kw)
    assert np.array_equal(o1, o2), where
    assert_same_info(i1, i2, where)


@pytest.mark.parametrize("mode", ["NextStep", "SameStep", "Disabled"])
def test_partial_resets_identical_to_sync_vector_env(env_id, mode):
    """reset(options={"reset_mask": m}) with seeds, without, and with other options; in Disabled
    mode the caller resets every ended sub-env so, as Gymnasium requires."""
    native, sync = _pair(env_id, mode)
    _same_reset(native, sync, "reset", seed=3)
    acts = np.random.default_rng(2).uniform(-1, 1, (16, N, 2)).astype(np.float32)
    ends = 0
    for k, a in enumerate(acts):
        r1, r2 = native.step(a), sync.step(a)
        for x, y in zip(r1[:4], r2[:4]):
            assert np.array_equal(x, y) and x.dtype == y.dtype, (mode, k)
        assert_same_info(r1[4], r2[4], f"step {k}")
        ended = r1[2] | r1[3]
        ends += int(ended.sum())
        if k == 1:  # sub-env 1 restarts early, seeded: from now on the sub-envs end at different steps
            _same_reset(native, sync, f"mask {k}", seed=11, options={"reset_mask": np.array([False, True, False])})
        elif k == 10:  # with a reset option beside the mask, no seed (each continues its generator)
            m = np.array([True, False, True])
            _same_reset(native, sync, f"mask {k}", options={"reset_mask": m, "x0_m": 0.01})
        elif ended.any() and (mode == "Disabled" or k % 2 == 0):  # other modes: before their autoreset
            _same_reset(native, sync, f"ended {k}", options={"reset_mask": ended})
    assert ends >= N  # the rollout crossed episode ends


def test_disabled_autoreset_refuses_to_step_an_ended_sub_env():
    venv = gym.make_vec("ServoPneumatic-v0", num_envs=2, max_episode_steps=2, autoreset_mode="Disabled")
    assert venv.metadata["autoreset_mode"] == AutoresetMode.DISABLED
    venv.reset(seed=0)
    a = np.zeros((2, 2), np.float32)
    venv.step(a)
    _, _, te, tr, _ = venv.step(a)
    assert tr.all()
    snap = venv._b.states.copy()
    with pytest.raises(ValueError, match=r"sub-envs \[0, 1\] ended"):
        venv.step(a)
    assert np.array_equal(venv._b.states, snap)  # nothing stepped
    venv.reset(options={"reset_mask": np.array([True, False])})
    with pytest.raises(ValueError, match=r"sub-envs \[1\] ended"):
        venv.step(a)
    venv.reset(options={"reset_mask": np.array([False, True])})
    venv.step(a)


def test_reset_mask_is_checked_as_sync_vector_env_does_and_options_are_not_mutated():
    venv = gym.make_vec("ServoPneumatic-v0", num_envs=2)
    venv.reset(seed=0)
    for bad, exc in (([True, False], TypeError), (np.array([1, 0]), TypeError), (np.array([True]), ValueError)):
        with pytest.raises(exc, match="reset_mask"):
            venv.reset(options={"reset_mask": bad})
    with pytest.raises(ValueError, match="reset_mask"):
        venv.reset(options={"reset_mask": np.zeros(2, bool)})
    options = {"reset_mask": np.array([False, True])}
    venv.reset(options=options)
    assert "reset_mask" in options
