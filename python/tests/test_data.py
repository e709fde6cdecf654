"""Datasets from numpy arrays and files: validation, views without copies, round trips."""

import numpy as np
import pytest

import batchirl


def test_from_arrays_derives_episodes_and_keeps_values(demo_arrays, demos):
    n = len(demo_arrays["rewards"])
    assert demos.num_transitions == len(demos) == n
    assert demos.num_episodes == 4
    assert demos.action_kind == "discrete" and demos.num_actions == 2 and demos.obs_dim == 4
    np.testing.assert_array_equal(demos.observations, demo_arrays["observations"])
    np.testing.assert_array_equal(demos.actions, demo_arrays["actions"])
    np.testing.assert_array_equal(demos.rewards, demo_arrays["rewards"])
    np.testing.assert_array_equal(demos.truncated, demo_arrays["truncated"])
    starts = demos.episode_starts
    assert starts[0] == 0 and starts[-1] == n and len(starts) == 5
    # The expert holds the pole for 200 steps: every episode is cut by the time limit.
    assert list(np.diff(starts)) == [200] * 4
    assert demos.episode_returns() == [200.0] * 4


def test_arrays_are_read_only_views(demos):
    a = demos.observations
    b = demos.observations
    assert not a.flags.writeable
    assert np.shares_memory(a, b)  # both view the dataset's own memory: no copy
    with pytest.raises(ValueError):
        a[0, 0] = 1.0


def test_explicit_episode_starts_and_an_unflagged_end():
    obs = np.arange(12, dtype=np.float32).reshape(6, 2)
    d = batchirl.Dataset.from_arrays(obs, np.array([0, 1, 2, 0, 1, 2]), obs + 1,
                                     episode_starts=[0, 2])
    assert d.num_episodes == 2 and d.num_actions == 3
    assert list(d.episode_starts) == [0, 2, 6]
    # Neither flag on an episode's last transition: stored as truncated (the MDP did not end).
    assert list(d.truncated) == [False, True, False, False, False, True]
    assert list(d.subset([1]).episode_starts) == [0, 4]


@pytest.mark.parametrize("field, value, message", [
    ("observations", np.full((3, 2), np.nan, np.float32), "observations: contains NaN"),
    ("next_observations", np.zeros((3, 5), np.float32), "next_observations: expected 2 columns"),
    ("actions", np.array([0, 1]), "actions: expected 3 values"),
    ("rewards", np.array([0.0, np.nan, 1.0]), "reward"),
    ("terminated", np.array([0, 2, 0]), "terminated\\[1\\]: expected 0/1"),
])
def test_bad_arrays_raise_naming_the_field(field, value, message):
    args = dict(observations=np.zeros((3, 2), np.float32), actions=np.array([0, 1, 0]),
                next_observations=np.zeros((3, 2), np.float32))
    args[field] = value
    with pytest.raises(batchirl.Error, match=message):
        batchirl.Dataset.from_arrays(**args)


def test_flags_only_at_episode_ends():
    obs = np.zeros((3, 1), np.float32)
    with pytest.raises(batchirl.Error):
        batchirl.Dataset.from_arrays(obs, np.array([0, 1, 0]), obs,
                                     terminated=[1, 0, 0], episode_starts=[0])


def test_continuous_actions_make_a_box_dataset():
    obs = np.zeros((4, 3), np.float32)
    d = batchirl.Dataset.from_arrays(obs, np.linspace(-1, 1, 8).reshape(4, 2), obs)
    assert d.action_kind == "continuous" and d.actions.shape == (4, 2)


@pytest.mark.parametrize("name", ["demos.h5", "demos.csv", "minari-demos"])
def test_save_and_load_round_trip(demos, tmp_path, name):
    path = tmp_path / name
    demos.save(str(path))
    back = batchirl.load_dataset(str(path))
    assert back.num_episodes == demos.num_episodes
    np.testing.assert_array_equal(back.observations, demos.observations)
    np.testing.assert_array_equal(back.actions, demos.actions)
    np.testing.assert_array_equal(back.truncated, demos.truncated)


def test_reading_the_committed_d4rl_sample(repo):
    d = batchirl.load_dataset(str(repo / "tests/data/datasets/d4rl_cartpole_v1_sample.hdf5"))
    assert d.num_transitions > 0 and d.obs_dim == 4
    with pytest.raises(batchirl.Error, match="no_such_file"):
        batchirl.load_dataset(str(repo / "no_such_file.h5"))


def test_split_is_by_whole_episodes_and_disjoint(demos):
    s = batchirl.split_episodes(demos, train_fraction=0.5, seed=1, test_fraction=0.25)
    ids = s["train_episodes"] + s["validation_episodes"] + s["test_episodes"]
    assert sorted(ids) == [0, 1, 2, 3]
    assert len(s["test_episodes"]) == 1
    assert s["test"].num_transitions == 200


def test_sa_only_datasets(demo_arrays, tmp_path, quick_settings):
    arrays = {k: v for k, v in demo_arrays.items() if k != "next_observations"}
    d = batchirl.Dataset.from_arrays(**arrays, env_id="CartPole-v0", num_actions=2)
    assert not d.has_next_observations and d.next_observations is None
    for name in ["sa.h5", "sa.csv"]:
        d.save(str(tmp_path / name))
        back = batchirl.load_dataset(str(tmp_path / name))
        assert not back.has_next_observations
        np.testing.assert_array_equal(back.observations, d.observations)
    with pytest.raises(batchirl.Error, match="no next observations"):
        d.save(str(tmp_path / "minari-sa"))
    # bc runs on it; tril's transition head needs s'.
    run = batchirl.run_irl(d, tmp_path / "bc", method="bc", seed=1, settings=quick_settings,
                           quiet=True)
    assert run.policy.probabilities(np.asarray(d.observations)).shape == (d.num_transitions, 2)
    with pytest.raises(batchirl.Error, match="method tril needs next observations"):
        batchirl.run_irl(d, tmp_path / "tril", method="tril", settings=quick_settings, quiet=True)
