"""Dynamics model fitting, the training loop's checkpoint/resume, and model files."""

import numpy as np
import pandas as pd
import pytest
import torch

import hpm.training.loop as loop
from hpm.data.episodes import Episodes, collect_random_episodes
from hpm.data.transitions import TransitionSet
from hpm.methods import Dims
from hpm.models.dynamics import DynamicsConfig
from hpm.models.world import WorldModel
from hpm.planning.cem import CEMConfig
from hpm.training.loop import TrainConfig, TrainingError, load_world, train


def linear_system_episodes(rng, a_matrix, b_matrix, episodes=20, steps=50):
    parts = []
    for k in range(episodes):
        s = rng.normal(size=a_matrix.shape[0])
        obs, act, nxt = [], [], []
        for _ in range(steps):
            a = rng.uniform(-1, 1, size=b_matrix.shape[1])
            s_next = a_matrix @ s + b_matrix @ a
            obs.append(s), act.append(a), nxt.append(s_next)
            s = s_next
        parts.append(Episodes(env="pendulum", split="train", setting={"mass": 1.0, "length": 1.0}, seed=k,
                              observations=np.array(obs), actions=np.array(act), rewards=np.zeros(steps),
                              next_observations=np.array(nxt), episode=np.zeros(steps, dtype=np.int64),
                              timestep=np.arange(steps)))
    return parts


@pytest.mark.parametrize("probabilistic", [False, True])
def test_model_recovers_a_known_linear_system(probabilistic):
    rng = np.random.default_rng(0)
    a_matrix = np.array([[0.9, 0.2, 0.0], [-0.1, 0.8, 0.1], [0.0, 0.3, 0.7]])
    b_matrix = np.array([[0.5, 0.0], [0.0, 0.3], [0.2, -0.4]])
    data = TransitionSet.from_episodes(linear_system_episodes(rng, a_matrix, b_matrix), history_length=3)
    config = TrainConfig(env="pendulum", method="vanilla", method_kind="vanilla", seed=0, base_seed=0,
                         episode_length=50, train_settings=[{"mass": 1.0, "length": 1.0}],
                         dynamics=DynamicsConfig(hidden=64, layers=2, ensemble_size=2, probabilistic=probabilistic),
                         epochs=60, batch_size=64, learning_rate=3e-3)
    torch.manual_seed(0)
    world = WorldModel(Dims(3, 2, 2, 3), "vanilla", {}, config.dynamics)
    optimizer = torch.optim.Adam(world.parameters(), lr=config.learning_rate)
    loop.fit(world, optimizer, data, config, np.random.default_rng(0))
    s = torch.as_tensor(rng.normal(size=(500, 3)), dtype=torch.float32)
    a = torch.as_tensor(rng.uniform(-1, 1, size=(500, 2)), dtype=torch.float32)
    truth = s @ torch.as_tensor(a_matrix.T, dtype=torch.float32) + a @ torch.as_tensor(b_matrix.T, dtype=torch.float32)
    expand = lambda x: x[None].expand(2, *x.shape)  # noqa: E731
    predicted = world.dynamics.predict_next(expand(s), expand(a), expand(s[:, :0])).mean(0)
    relative = ((predicted - truth) ** 2).mean() / ((truth - s) ** 2).mean()
    assert relative < 0.02, f"relative squared error {relative:.4f}"


def tiny_config(**overrides):
    settings = [{"mass": 0.8, "length": 0.8}, {"mass": 1.2, "length": 1.2}]
    base = dict(env="pendulum", method="oracle", method_kind="oracle", seed=0, base_seed=0, episode_length=25,
                train_settings=settings, dynamics=DynamicsConfig(hidden=32, layers=2, ensemble_size=2),
                planner=CEMConfig(horizon=5, population=20, elites=5, iterations=2), particles=2, iterations=3,
                epochs=2, batch_size=32, episodes_per_iteration=2)
    base.update(overrides)
    return TrainConfig(**base)


@pytest.fixture(scope="module")
def initial_data():
    return [collect_random_episodes("pendulum", "train", s, 2, 25, 0) for s in tiny_config().train_settings]


def model_state(path):
    return torch.load(path, weights_only=False)["state_dict"]


def test_resumed_training_equals_uninterrupted(tmp_path, initial_data, monkeypatch):
    config = tiny_config()
    train(config, initial_data, tmp_path / "whole")

    real_fit, calls = loop.fit, []

    def interrupted_fit(*args, **kwargs):
        calls.append(1)
        if len(calls) == 3:  # killed during iteration 2, after iteration 1's checkpoint
            raise KeyboardInterrupt
        return real_fit(*args, **kwargs)

    monkeypatch.setattr(loop, "fit", interrupted_fit)
    with pytest.raises(KeyboardInterrupt):
        train(config, initial_data, tmp_path / "resumed")
    assert not (tmp_path / "resumed" / "model.pt").exists()  # nothing that looks finished
    monkeypatch.setattr(loop, "fit", real_fit)
    train(config, initial_data, tmp_path / "resumed")

    whole, resumed = model_state(tmp_path / "whole" / "model.pt"), model_state(tmp_path / "resumed" / "model.pt")
    assert whole.keys() == resumed.keys()
    for key in whole:
        torch.testing.assert_close(resumed[key], whole[key], rtol=0, atol=0, msg=key)
    logs = [pd.read_csv(tmp_path / d / "log.csv").drop(columns="wall_time_s") for d in ("whole", "resumed")]
    pd.testing.assert_frame_equal(*logs)
    assert list(logs[0]["iteration"]) == [0, 1, 2] and logs[0]["train_return"].notna().sum() == 2


def test_checkpoint_from_another_config_is_refused(tmp_path, initial_data):
    train(tiny_config(iterations=1), initial_data, tmp_path)
    (tmp_path / "model.pt").unlink()
    with pytest.raises(TrainingError, match="written by another config"):
        train(tiny_config(iterations=1, learning_rate=0.01), initial_data, tmp_path)
    assert (tmp_path / "checkpoint" / "last.pt").exists()  # kept, not deleted


def test_model_file_round_trip_and_corruption(tmp_path, initial_data):
    world = train(tiny_config(iterations=1), initial_data, tmp_path)
    loaded, config = load_world(tmp_path / "model.pt")
    assert config == tiny_config(iterations=1)
    for key, value in world.state_dict().items():
        torch.testing.assert_close(loaded.state_dict()[key], value)
    (tmp_path / "model.pt").write_bytes(b"not a model")
    with pytest.raises(TrainingError, match="model.pt is unreadable"):
        load_world(tmp_path / "model.pt")


def test_context_encoder_is_trained_by_the_prediction_loss(initial_data):
    config = tiny_config(method="context", method_kind="context", method_options={"context_dim": 4})
    world = loop.build_world(config, 3, 1, 4)
    before = [p.detach().clone() for p in world.method.encoder.parameters()]
    optimizer = torch.optim.Adam(world.parameters(), lr=1e-3)
    loop.fit(world, optimizer, TransitionSet.from_episodes(initial_data, 10), config, np.random.default_rng(0))
    assert all(not torch.equal(b, a) for b, a in zip(before, world.method.encoder.parameters()))


def test_histories_hold_the_previous_pairs(initial_data):
    data = TransitionSet.from_episodes(initial_data, 10)
    t = 12  # in the first episode, step 12: history = pairs of steps 2..11
    deltas = data.next_observations - data.observations
    torch.testing.assert_close(data.histories[t, :, :3], deltas[2:12])
    torch.testing.assert_close(data.histories[t, :, 3:], data.actions[2:12])
    assert torch.all(data.histories[25] == 0)  # the second episode starts afresh
    assert data.num_trajectories == 4
