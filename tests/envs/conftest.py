import gymnasium as gym
import numpy as np
import pytest

import pneumatic_gym  # noqa: F401  (registers the envs)
from pneumatic_gym.envs import ENV_IDS as REGISTERED_IDS

ENV_IDS = tuple(REGISTERED_IDS)  # the registry, not a copy


def rollout(env, seed, actions):
    """(obs, rewards, infos) of a seeded rollout; resets on episode end."""
    obs, _ = env.reset(seed=seed)
    out = [obs]
    rews = []
    for a in actions:
        obs, r, term, trunc, _ = env.step(a)
        out.append(obs)
        rews.append(r)
        if term or trunc:
            obs, _ = env.reset()
            out.append(obs)
    return np.array(out), np.array(rews)


@pytest.fixture(params=ENV_IDS)
def env_id(request):
    return request.param


@pytest.fixture
def actions():
    return np.random.default_rng(123).uniform(-1.2, 1.2, size=(60, 2)).astype(np.float32)


@pytest.fixture
def make():
    made = []

    def _make(env_id, **kw):
        e = gym.make(env_id, **kw)
        made.append(e)
        return e

    yield _make
    for e in made:
        e.close()


def mp4_seconds(folder) -> float:
    """Playing time of the one mp4 a recorder wrote in ``folder``, as the file says."""
    from moviepy import VideoFileClip

    (path,) = list(folder.glob("*.mp4"))
    clip = VideoFileClip(str(path))
    try:
        return clip.duration
    finally:
        clip.close()
