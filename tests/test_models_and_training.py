"""Dynamics model fitting, the training loop's checkpoint/resume (also after a real kill),
divergence, model files from another config, and the compute device."""

import dataclasses
import json
import signal
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest
import torch
from paper_config import dynamics, planner, training

import hpm.training.loop as loop
from hpm import cli, matmul
from hpm.data.episodes import Episodes
from hpm.data.transitions import TransitionSet
from hpm.device import resolve_device
from hpm.evaluation.returns import evaluate_returns
from hpm.interaction import collect_random_episodes
from hpm.io import load_torch, save_torch
from hpm.methods import Dims
from hpm.training.loop import TrainingError, train
from hpm.world import ModelFileError, WorldModel, load_world, save_world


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
    config = training(method="vanilla", method_kind="vanilla", seed=0, base_seed=0,
                      episode_length=50, train_settings=[{"mass": 1.0, "length": 1.0}],
                      dynamics=dynamics(hidden=64, layers=2, ensemble_size=2, probabilistic=probabilistic),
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


@pytest.mark.parametrize("kernel", ["blas", pytest.param("onednn", marks=pytest.mark.skipif(
    not matmul.onednn_available(), reason="this torch build has no oneDNN linear op"))])
def test_a_fit_steps_flops_match_a_hand_count(kernel):
    """Vanilla: one ensemble MLP pass forward; backward the weight gradient of every layer and
    the input gradient of every layer but the first (its input needs none); counted alike
    whichever kernel runs the matmuls (hpm.matmul)."""
    from hpm.training.cost import fit_step_flops

    before = matmul.set_backend(kernel)

    rng = np.random.default_rng(0)
    data = TransitionSet.from_episodes(linear_system_episodes(rng, np.eye(3) * 0.9, np.ones((3, 2)) * 0.1, 4, 40),
                                       history_length=3)
    config = training(method="vanilla", method_kind="vanilla", seed=0, base_seed=0, episode_length=40,
                      train_settings=[{"mass": 1.0, "length": 1.0}], batch_size=40,
                      dynamics=dynamics(hidden=16, layers=2, ensemble_size=3, probabilistic=True))
    world = WorldModel(Dims(3, 2, 2, 3), "vanilla", {}, config.dynamics)
    sampler = loop.SegmentSampler(data, config, 3)
    rows = sampler.trajectories_per_batch * sampler.per_trajectory * sampler.segment_length  # per member
    sizes = [3 + 2, 16, 16, 2 * 3]  # (s, a) -> mean and log-variance of the delta
    layer = [2 * 3 * rows * a * b for a, b in zip(sizes[:-1], sizes[1:], strict=True)]
    hand = sum(layer) + sum(layer) + sum(layer[1:])  # forward, weight gradients, input gradients
    optimizer = torch.optim.Adam(world.parameters(), lr=1e-3)
    try:
        assert fit_step_flops(world, optimizer, data, config, np.random.default_rng(0)) == hand
    finally:
        matmul.set_backend(before)


def test_the_fits_fused_adam_follows_the_per_tensor_adam():
    """make_optimizer's fused Adam takes the same steps as torch's per-tensor loop, to float
    rounding, over a fit of CaDM (encoder, forward and backward models; no discrete choice such
    as HPM's top-k or TMCL's winning head, where a last-bit difference may flip a choice)."""
    rng = np.random.default_rng(0)
    data = TransitionSet.from_episodes(linear_system_episodes(rng, np.eye(3) * 0.9, np.ones((3, 2)) * 0.1, 4, 40),
                                       history_length=3)
    config = training(method="cadm", method_kind="cadm", seed=0, base_seed=0, episode_length=40,
                      train_settings=[{"mass": 1.0, "length": 1.0}], batch_size=40, epochs=10, weight_decay=1e-4,
                      dynamics=dynamics(hidden=16, layers=2, ensemble_size=2))
    states, initial = [], None
    for make in (loop.make_optimizer, lambda w, c: torch.optim.Adam(w.parameters(), lr=c.learning_rate,
                                                                     weight_decay=c.weight_decay, foreach=False)):
        torch.manual_seed(0)
        world = WorldModel(Dims(3, 2, 2, 3), "cadm", {}, config.dynamics)
        initial = {k: v.clone() for k, v in world.state_dict().items()}
        loop.fit(world, make(world, config), data, config, np.random.default_rng(0))
        states.append(world.state_dict())
    fused, per_tensor = states
    assert not torch.allclose(fused["method.encoder.net.0.weight"], initial["method.encoder.net.0.weight"],
                              atol=1e-3)  # the fit moved them
    for name, value in per_tensor.items():
        assert torch.allclose(fused[name], value, atol=1e-5, rtol=1e-5), name


def test_a_checkpoint_of_the_per_tensor_adam_resumes_fused():
    config = tiny_config()
    world = WorldModel(Dims(3, 1, 2, 3), "vanilla", {}, config.dynamics)
    per_tensor = torch.optim.Adam(world.parameters(), lr=config.learning_rate)
    sum(p.sum() for p in world.parameters()).backward()
    per_tensor.step()
    resumed = loop.make_optimizer(world, config)
    loop.load_optimizer_state(resumed, per_tensor.state_dict())
    assert all(group["fused"] for group in resumed.param_groups)
    resumed.step()  # the per-tensor state (moments, step counts) serves the fused kernel
    assert int(resumed.state[next(world.parameters())]["step"]) == 2


def tiny_config(**overrides):
    settings = [{"mass": 0.8, "length": 0.8}, {"mass": 1.2, "length": 1.2}]
    base = dict(env="pendulum", method="oracle", method_kind="oracle", seed=0, base_seed=0, episode_length=25,
                train_settings=settings, dynamics=dynamics(hidden=32, layers=2, ensemble_size=2),
                planner=planner(horizon=5, population=20, elites=5, iterations=2), particles=2, iterations=3,
                epochs=2, batch_size=32, episodes_per_iteration=2)
    base.update(overrides)
    return training(**base)


@pytest.fixture(scope="module")
def initial_data():
    return [collect_random_episodes("pendulum", "train", s, 2, 25, 0) for s in tiny_config().train_settings]


def model_state(path):
    return torch.load(path, weights_only=False)["state_dict"]


def test_resumed_training_equals_uninterrupted(tmp_path, initial_data, monkeypatch):
    config = tiny_config()
    train(config, initial_data, tmp_path / "whole")
    cut_off_during_fit(3, config, initial_data, tmp_path / "resumed", monkeypatch)  # after iteration 1's checkpoint
    train(config, initial_data, tmp_path / "resumed")

    whole, resumed = model_state(tmp_path / "whole" / "model.pt"), model_state(tmp_path / "resumed" / "model.pt")
    assert whole.keys() == resumed.keys()
    for key in whole:
        torch.testing.assert_close(resumed[key], whole[key], rtol=0, atol=0, msg=key)
    logs = [pd.read_csv(tmp_path / d / "log.csv").drop(columns="wall_time_s") for d in ("whole", "resumed")]
    pd.testing.assert_frame_equal(*logs)
    assert list(logs[0]["iteration"]) == [0, 1, 2] and logs[0]["train_return"].notna().sum() == 2


def cut_off_during_fit(fit_number, config, initial_data, run_dir, monkeypatch):
    """Train until the `fit_number`-th fit (1-based, one per iteration), then stop as a kill would:
    the previous iteration's checkpoint stays, and nothing that looks finished."""
    real_fit, calls = loop.fit, []

    def interrupted_fit(*args, **kwargs):
        calls.append(1)
        if len(calls) == fit_number:
            raise KeyboardInterrupt
        return real_fit(*args, **kwargs)

    with monkeypatch.context() as patched:
        patched.setattr(loop, "fit", interrupted_fit)
        with pytest.raises(KeyboardInterrupt):
            train(config, initial_data, run_dir)
    assert (run_dir / "checkpoint" / "last.pt").exists() and not (run_dir / "model.pt").exists()


def test_checkpoint_from_another_config_is_refused(tmp_path, initial_data, monkeypatch):
    cut_off_during_fit(2, tiny_config(iterations=2), initial_data, tmp_path, monkeypatch)
    with pytest.raises(TrainingError, match="written by another config"):
        train(tiny_config(iterations=2, learning_rate=0.01), initial_data, tmp_path)
    assert (tmp_path / "checkpoint" / "last.pt").exists()  # kept, not deleted


def test_checkpoint_from_another_planner_format_is_refused(tmp_path, initial_data, monkeypatch):
    """Changing `precision` reruns the train job; a checkpoint left by a cut-off float32 run must
    not go on collecting its MPC episodes in bfloat16."""
    cut_off_during_fit(2, tiny_config(iterations=2), initial_data, tmp_path, monkeypatch)
    with pytest.raises(TrainingError, match="planner in float32, this job plans in bfloat16"):
        train(tiny_config(iterations=2), initial_data, tmp_path, planner_dtype=torch.bfloat16)
    assert (tmp_path / "checkpoint" / "last.pt").exists()  # kept, not deleted


def test_checkpoint_for_other_initial_data_is_refused(tmp_path, initial_data, monkeypatch):
    """The same train config on other data (collect's episodes per setting changed, say) must
    not resume the old run's checkpoint."""
    cut_off_during_fit(2, tiny_config(iterations=2), initial_data, tmp_path, monkeypatch)
    other = [collect_random_episodes("pendulum", "train", s, 2, 25, 1) for s in tiny_config().train_settings]
    with pytest.raises(TrainingError, match="for other initial data"):
        train(tiny_config(iterations=2), other, tmp_path)
    assert (tmp_path / "checkpoint" / "last.pt").exists()  # kept, not deleted


def test_a_finished_run_keeps_no_checkpoint_so_a_rerun_trains_anew(tmp_path, initial_data, monkeypatch, capsys):
    """Rerunning a finished train job (snakemake --forcerun train, or after a code change) fits
    every iteration again instead of resuming at the last one and writing the old model back."""
    config = tiny_config(iterations=2)
    train(config, initial_data, tmp_path)
    assert (tmp_path / "model.pt").exists() and not (tmp_path / "checkpoint").exists()
    fits = []
    real_fit = loop.fit
    monkeypatch.setattr(loop, "fit", lambda *args, **kwargs: fits.append(1) or real_fit(*args, **kwargs))
    capsys.readouterr()
    train(config, initial_data, tmp_path)
    assert len(fits) == 2 and "resuming" not in capsys.readouterr().out


def test_model_file_round_trip_and_corruption(tmp_path, initial_data):
    world = train(tiny_config(iterations=1), initial_data, tmp_path)
    loaded, config = load_world(tmp_path / "model.pt")
    assert config == tiny_config(iterations=1)
    saved = (tmp_path / "model.pt").read_bytes()
    save_world(loaded, config, tmp_path / "again.pt")
    assert (tmp_path / "again.pt").read_bytes() == saved  # the same model, the same bytes
    for key, value in world.state_dict().items():
        torch.testing.assert_close(loaded.state_dict()[key], value)
    assert config.planner.noise_beta is None  # a CEM model file holds none of iCEM's options
    icem_config = dataclasses.replace(config, planner=planner(kind="icem", horizon=5, population=20, elites=5,
                                                              iterations=2))
    save_world(loaded, icem_config, tmp_path / "icem.pt")
    without_bounds = load_torch(tmp_path / "icem.pt")
    for key in ("bounds", "execute"):  # an iCEM model file saved before the two options
        del without_bounds["config"]["planner"][key]
    save_torch(without_bounds, tmp_path / "without_bounds.pt")
    old_planner = load_world(tmp_path / "without_bounds.pt")[1].planner
    assert (old_planner.bounds, old_planner.execute) == ("cap", "best")  # how such a model planned
    (tmp_path / "model.pt").write_bytes(b"not a model")
    with pytest.raises(ModelFileError, match="model.pt is unreadable"):
        load_world(tmp_path / "model.pt")


def test_context_encoder_is_trained_by_the_prediction_loss(initial_data):
    config = tiny_config(method="context", method_kind="context", method_options={"context_dim": 4})
    world = loop.build_world(config, 3, 1, 4)
    before = [p.detach().clone() for p in world.method.encoder.parameters()]
    optimizer = torch.optim.Adam(world.parameters(), lr=1e-3)
    loop.fit(world, optimizer, TransitionSet.from_episodes(initial_data, 10), config, np.random.default_rng(0))
    assert all(not torch.equal(b, a) for b, a in zip(before, world.method.encoder.parameters(), strict=True))


def test_histories_hold_the_previous_pairs(initial_data):
    data = TransitionSet.from_episodes(initial_data, 10)
    t = 12  # in the first episode, step 12: history = pairs of steps 2..11
    deltas = data.next_observations - data.observations
    torch.testing.assert_close(data.histories[t, :, :3], deltas[2:12])
    torch.testing.assert_close(data.histories[t, :, 3:], data.actions[2:12])
    assert torch.all(data.histories[25] == 0)  # the second episode starts afresh
    assert data.num_trajectories == 4


def write_data(initial_data, folder):
    paths = []
    for i, episodes in enumerate(initial_data):
        paths.append(str(folder / f"train{i}.npz"))
        episodes.save(paths[-1])
    return paths


def train_args(config, data_paths, run_dir):
    """`python -m hpm train`'s arguments for a config, its data files and a run folder."""
    return ["train", "--spec", json.dumps(dataclasses.asdict(config)), "--data", *data_paths, "--run-dir", str(run_dir),
            "--device", "cpu", "--precision", "float32"]


def train_command(config, data_paths, run_dir):
    return [sys.executable, "-m", "hpm", *train_args(config, data_paths, run_dir)]


def test_killed_training_process_resumes_to_the_same_model(tmp_path, initial_data):
    """SIGKILL a real training process after a checkpoint; rerun it: it resumes and ends where an
    uninterrupted run ends, bit for bit."""
    config = tiny_config(iterations=4)
    data = write_data(initial_data, tmp_path)
    subprocess.run(train_command(config, data, tmp_path / "whole"), check=True, capture_output=True)

    killed = tmp_path / "killed"
    process = subprocess.Popen(train_command(config, data, killed), stdout=subprocess.DEVNULL,
                               stderr=subprocess.DEVNULL)
    checkpoint = killed / "checkpoint" / "last.pt"
    while not checkpoint.exists() and process.poll() is None:
        time.sleep(0.01)
    process.send_signal(signal.SIGKILL)
    process.wait()
    assert checkpoint.exists() and not (killed / "model.pt").exists()  # killed between iterations 0 and 3
    resumed = subprocess.run(train_command(config, data, killed), check=True, capture_output=True, text=True)
    assert "resuming from iteration" in resumed.stdout

    whole, again = model_state(tmp_path / "whole" / "model.pt"), model_state(killed / "model.pt")
    for key in whole:
        torch.testing.assert_close(again[key], whole[key], rtol=0, atol=0, msg=key)
    logs = [pd.read_csv(d / "log.csv").drop(columns="wall_time_s") for d in (tmp_path / "whole", killed)]
    pd.testing.assert_frame_equal(*logs)


def test_diverging_training_names_the_run_and_keeps_its_checkpoint(tmp_path, initial_data, monkeypatch, capsys):
    """A NaN loss in iteration 1 stops the job with an error naming the run; iteration 0's
    checkpoint stays and no model file appears."""
    real_fit = loop.fit

    def nan_in_iteration_1(world, optimizer, data, config, rng, iteration=0):
        if iteration == 1:
            real_loss = world.method.loss
            world.method.loss = lambda *a, **k: {**real_loss(*a, **k), "total": torch.tensor(float("nan"))}
        return real_fit(world, optimizer, data, config, rng, iteration)

    monkeypatch.setattr(loop, "fit", nan_in_iteration_1)
    config = tiny_config(iterations=2)
    data = write_data(initial_data, tmp_path)
    assert cli.main(train_args(config, data, tmp_path / "run")) == 2
    message = capsys.readouterr().err
    assert "pendulum/oracle/seed0: loss diverged" in message and "epoch 0" in message
    assert torch.load(tmp_path / "run" / "checkpoint" / "last.pt", weights_only=False)["iteration"] == 0
    assert not (tmp_path / "run" / "model.pt").exists()


def test_evaluation_refuses_a_model_from_another_config(tmp_path, initial_data, capsys):
    train(tiny_config(iterations=1), initial_data, tmp_path / "run")
    model = tmp_path / "run" / "model.pt"
    expected = tiny_config(iterations=1, epochs=3).fingerprint()
    with pytest.raises(ModelFileError, match="model.pt was trained with another config"):
        load_world(model, expected)
    assert load_world(model, tiny_config(iterations=1).fingerprint())[1] == tiny_config(iterations=1)
    data = write_data(initial_data, tmp_path)
    out = tmp_path / "prediction.csv"
    code = cli.main(["prediction", "--model", str(model), "--fingerprint", expected, "--heldout-data", data[0],
                     "--test-data", data[1], "--horizons", "1", "--out", str(out)])
    assert code == 2 and "trained with another config" in capsys.readouterr().err
    assert model.exists() and not out.exists()  # the model is kept; nothing half-written


def test_damaged_checkpoint_is_named(tmp_path, initial_data):
    (tmp_path / "checkpoint").mkdir()
    (tmp_path / "checkpoint" / "last.pt").write_bytes(b"\x00" * 100)
    with pytest.raises(TrainingError, match="checkpoint .*last.pt is unreadable"):
        train(tiny_config(iterations=1), initial_data, tmp_path)
    assert (tmp_path / "checkpoint" / "last.pt").read_bytes() == b"\x00" * 100  # left for the user to inspect


def test_device_resolution():
    assert resolve_device("cpu") == torch.device("cpu")
    assert resolve_device("auto") == torch.device("cuda" if torch.cuda.is_available() else "cpu")
    with pytest.raises(ValueError, match="config key 'device': 'tpu' is not one of"):
        resolve_device("tpu")
    if not torch.cuda.is_available():
        with pytest.raises(ValueError, match="torch sees no CUDA device"):
            resolve_device("cuda")


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs a CUDA GPU")
def test_cpu_and_gpu_training_and_planning_agree(tmp_path, initial_data):
    """The same config on CPU and GPU: the losses of the first fit agree closely; later iterations
    plan on different floating-point paths, so returns agree only within a tolerance."""
    config = tiny_config(iterations=2, method="hpm", method_kind="hpm", method_options={})
    worlds = {d: train(config, initial_data, tmp_path / d, device=d) for d in ("cpu", "cuda")}
    logs = {d: pd.read_csv(tmp_path / d / "log.csv") for d in worlds}
    assert np.isclose(logs["cpu"]["loss_total"][0], logs["cuda"]["loss_total"][0], rtol=1e-3)
    spec = dict(env_name="pendulum", method="hpm", seed=0, base_seed=0, splits={"test": config.train_settings},
                episodes_per_setting=1, episode_length=25, planner=config.planner, history_length=10, particles=2)
    returns = {d: evaluate_returns(world=load_world(tmp_path / d / "model.pt")[0], device=d, **spec) for d in worlds}
    assert np.allclose(returns["cpu"]["return"], returns["cuda"]["return"], rtol=0.2, atol=20)
