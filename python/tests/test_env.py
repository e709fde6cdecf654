"""The environments through Gymnasium's API, checked against starts Gymnasium 1.4 recorded."""

import csv

import numpy as np
import pytest

import batchirl


def recorded_resets(repo):
    ids = {"CartPole": "CartPole-v1", "MountainCar": "MountainCar-v0", "Acrobot": "Acrobot-v1"}
    with open(repo / "tests/data/gymnasium/resets.csv", newline="") as f:
        for row in csv.DictReader(f):
            obs = [float(row[k]) for k in sorted(row) if k.startswith("obs_") and row[k] != ""]
            yield ids[row["env"]], int(row["seed"]), row["second_reset"] == "1", obs


def test_reset_matches_gymnasium_bit_for_bit(repo):
    checked = 0
    for env_id, seed, second, want in recorded_resets(repo):
        env = batchirl.make(env_id)
        obs, info = env.reset(seed=seed)
        if second:  # reset() without a seed continues the generator, as Gymnasium's
            obs, info = env.reset()
        assert info == {}
        assert obs.dtype == np.float32
        np.testing.assert_array_equal(obs, np.array(want, dtype=np.float32))
        checked += 1
    assert checked > 20


def test_step_signature_spaces_and_time_limit():
    env = batchirl.make("CartPole-v0")
    assert env.spec.id == "CartPole-v0" and env.spec.max_episode_steps == 200
    assert env.action_space.n == 2 and env.action_space.shape == ()
    assert env.observation_space.shape == (4,)
    assert env.observation_space.dtype == np.float32
    obs, _ = env.reset(seed=7)
    assert obs in env.observation_space
    steps, ret = 0, 0.0
    while True:
        a = env.action_space.sample()
        assert a in env.action_space
        obs, r, terminated, truncated, info = env.step(a)
        steps += 1
        ret += r
        assert isinstance(terminated, bool) and isinstance(truncated, bool) and info == {}
        if terminated or truncated:
            break
    assert ret == steps  # +1 per step on CartPole
    assert 1 <= steps <= 200


def test_numpy_integer_actions_and_bad_actions():
    env = batchirl.make("MountainCar-v0")
    env.reset(seed=0)
    env.step(np.int64(2))
    with pytest.raises(batchirl.Error, match="action"):
        env.step(3)
    with pytest.raises(batchirl.Error, match="integer"):
        env.step(0.5)
    with pytest.raises(batchirl.Error, match="seed must be >= 0"):
        env.reset(seed=-1)
    with pytest.raises(batchirl.Error, match="CartPole-v0"):  # the message lists the known ids
        batchirl.make("NoSuchEnv-v0")


def test_env_ids_and_large_seeds():
    assert {"CartPole-v0", "CartPole-v1", "MountainCar-v0", "Acrobot-v1"} <= set(batchirl.env_ids())
    env = batchirl.make("Acrobot-v1")
    a, _ = env.reset(seed=2**70)  # Gymnasium accepts seeds beyond 64 bits
    b, _ = env.reset(seed=2**70)
    np.testing.assert_array_equal(a, b)


@pytest.mark.skipif("LunarLander-v3" not in batchirl.env_ids(), reason="built without Box2D")
def test_lunar_lander_through_the_gymnasium_api():
    env = batchirl.make("LunarLander-v3")
    assert env.spec.max_episode_steps == 1000 and env.action_space.n == 4
    assert env.observation_space.shape == (8,)
    a, _ = env.reset(seed=3)
    b, _ = env.reset(seed=3)
    np.testing.assert_array_equal(a, b)
    assert a in env.observation_space
    # Doing nothing ends in a crash: reward −100, terminated.
    while True:
        obs, r, terminated, truncated, _ = env.step(0)
        if terminated or truncated:
            break
    assert terminated and r == -100.0
