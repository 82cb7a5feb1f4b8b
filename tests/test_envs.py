"""The six perturbed environments: settings reach the simulator, rewards are exact, seeds repeat."""

import numpy as np
import pytest
import torch

import hpm.envs as envs

TRAIN_FACTOR, TEST_FACTOR = 1.1, 1.6


def uniform_setting(name, factor):
    return {p: factor for p in envs.parameters(name)}


@pytest.mark.parametrize("name", list(envs.ENVS))
def test_the_unit_setting_gives_every_scale_factor_at_one(name):
    assert envs.unit_setting(name) == uniform_setting(name, 1.0)
    assert list(envs.unit_setting(name)) == list(envs.parameters(name))


def rollout(env, actions, seed):
    obs, _ = env.reset(seed=seed)
    observations, rewards, next_observations, flags = [], [], [], []
    for action in actions:
        next_obs, reward, terminated, truncated, _ = env.step(action)
        observations.append(obs)
        rewards.append(reward)
        next_observations.append(next_obs)
        flags.append((terminated, truncated))
        obs = next_obs
    return np.array(observations), np.array(rewards), np.array(next_observations), flags


def random_actions(env, steps, seed=0):
    return np.random.default_rng(seed).uniform(-1.5, 1.5, size=(steps, env.action_space.shape[0]))


@pytest.mark.parametrize("name", envs.ENV_NAMES)
@pytest.mark.parametrize("factor", [TRAIN_FACTOR, TEST_FACTOR])
def test_make_reset_step(name, factor):
    env = envs.make(name, uniform_setting(name, factor), seed=3)
    obs, info = env.reset()
    assert env.observation_space.contains(obs)
    assert info["setting"] == uniform_setting(name, factor)
    next_obs, reward, terminated, truncated, _ = env.step(env.action_space.sample())
    assert next_obs.shape == obs.shape and np.isfinite(next_obs).all()
    assert np.isfinite(reward) and not terminated and not truncated


def expected_parameters(name, original, factor):
    """What the simulator should hold for a uniform setting, from the paper's appendix A.1."""
    if name == "pendulum":
        return {"mass": original["mass"] * factor, "length": original["length"] * factor}
    mass = np.full(len(original["body_mass"]), factor)
    if name == "ant":  # two legs x m, the other two x 1/m, the torso unchanged
        mass = np.ones(len(original["body_mass"]))
        mass[2:8], mass[8:14] = factor, 1.0 / factor
    damping = factor if "damping" in envs.parameters(name) else 1.0
    return {
        "body_mass": original["body_mass"] * mass,
        "body_inertia": original["body_inertia"] * mass[:, None],
        "dof_damping": original["dof_damping"] * damping,
    }


@pytest.mark.parametrize("name", envs.ENV_NAMES)
@pytest.mark.parametrize("factor", [0.5, 1.5])
def test_simulator_holds_the_scaled_parameters(name, factor):
    original = envs.make(name, uniform_setting(name, 1.0)).model_parameters()
    env = envs.make(name, uniform_setting(name, factor), seed=0)
    expected = expected_parameters(name, original, factor)
    for _ in range(3):  # resets and repeated settings must not compound the scaling
        env.reset()
        env.set_setting(uniform_setting(name, factor))
        held = env.model_parameters()
        for key, value in expected.items():
            np.testing.assert_allclose(held[key], value, rtol=1e-12, err_msg=key)
    moved = [k for k in expected if not np.allclose(expected[k], original[k])]
    assert moved, "the setting changed nothing in the simulator"


def test_halfcheetah_compiles_without_the_deprecated_total_mass_to_the_same_model(capfd):
    """The stock file's settotalmass="14" is dropped before compiling and applied to the compiled
    model: the masses, inertias and derived constants are the stock compile's, bit for bit, and
    MuJoCo's deprecation warning no longer reaches the log."""
    import gymnasium

    env = envs.make("halfcheetah", uniform_setting("halfcheetah", 1.0))
    assert "settotalmass" not in "".join(capfd.readouterr())
    stock = gymnasium.make("HalfCheetah-v5").unwrapped.model  # the stock file, attribute and warning included
    for key in ("body_mass", "body_inertia", "body_subtreemass", "dof_invweight0", "body_invweight0", "dof_M0"):
        np.testing.assert_array_equal(getattr(env.base.model, key), getattr(stock, key), err_msg=key)
    assert env.base.model.body_mass.sum() == pytest.approx(14.0)


def test_ant_masses_move_in_opposite_directions():
    original = envs.make("ant", {"mass": 1.0}).model_parameters()["body_mass"]
    held = envs.make("ant", {"mass": 1.5}).model_parameters()["body_mass"]
    assert held[1] == original[1]
    assert np.all(held[2:8] > original[2:8]) and np.all(held[8:14] < original[8:14])


@pytest.mark.parametrize("name", envs.ENV_NAMES)
@pytest.mark.parametrize("factor", [TRAIN_FACTOR, TEST_FACTOR])
def test_planner_reward_equals_env_reward(name, factor):
    env = envs.make(name, uniform_setting(name, factor), seed=7)
    actions = random_actions(env, 150, seed=1)  # beyond [-1, 1]: the reward must clip like the env
    obs, rewards, next_obs, _ = rollout(env, actions, seed=7)
    predicted = envs.reward(name, torch.from_numpy(obs), torch.from_numpy(actions), torch.from_numpy(next_obs))
    np.testing.assert_allclose(predicted.numpy(), rewards, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("name", envs.ENV_NAMES)
def test_reward_is_batched_over_leading_dimensions(name):
    env = envs.make(name, uniform_setting(name, 1.0), seed=0)
    actions = random_actions(env, 12)
    obs, _, next_obs, _ = rollout(env, actions, seed=0)
    flat = envs.reward(name, obs, actions, next_obs)
    shaped = envs.reward(
        name,
        torch.from_numpy(obs).reshape(3, 4, -1),
        torch.from_numpy(actions).reshape(3, 4, -1),
        torch.from_numpy(next_obs).reshape(3, 4, -1),
    )
    assert shaped.shape == (3, 4)
    torch.testing.assert_close(shaped.reshape(-1), flat)


@pytest.mark.parametrize("name", envs.ENV_NAMES)
def test_same_seed_same_trajectory_and_settings_differ(name):
    actions = random_actions(envs.make(name, uniform_setting(name, 1.0)), 40)
    first = rollout(envs.make(name, uniform_setting(name, 0.5), seed=11), actions, seed=None)
    second = rollout(envs.make(name, uniform_setting(name, 0.5), seed=11), actions, seed=None)
    other = rollout(envs.make(name, uniform_setting(name, 1.5), seed=11), actions, seed=None)
    np.testing.assert_array_equal(first[2], second[2])
    np.testing.assert_array_equal(first[0][0], other[0][0])  # same start state ...
    assert not np.allclose(first[2], other[2])  # ... different dynamics


@pytest.mark.parametrize("name", envs.ENV_NAMES)
def test_no_early_termination_and_configured_length(name):
    env = envs.make(name, uniform_setting(name, TEST_FACTOR), seed=0, episode_length=60)
    *_, flags = rollout(env, random_actions(env, 60), seed=0)
    assert not any(terminated for terminated, _ in flags)
    assert [truncated for _, truncated in flags] == [False] * 59 + [True]


@pytest.mark.parametrize(
    "name, setting, fragment",
    [
        ("pendulum", {"mass": 1.0, "length": 1.0, "damping": 1.0}, "unknown parameter 'damping'"),
        ("halfcheetah", {"mass": 1.0}, "missing parameter 'damping'"),
        ("hopper", {"mass": 0.0}, "'mass' must be a number > 0"),
        ("ant", {"mass": -1.0}, "'mass' must be a number > 0"),
        ("swimmer", {"mass": 1.0, "damping": float("nan")}, "'damping' must be a number > 0"),
    ],
)
def test_bad_settings_are_refused(name, setting, fragment):
    with pytest.raises(envs.SettingError, match=fragment):
        envs.make(name, setting)
    env = envs.make(name, uniform_setting(name, 1.0))
    with pytest.raises(envs.SettingError, match=fragment):
        env.set_setting(setting)


def test_unknown_env_is_refused():
    with pytest.raises(KeyError, match="unknown env 'walker'"):
        envs.make("walker", {"mass": 1.0})
