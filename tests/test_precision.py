"""The planner's number format: the native-bfloat16 check, the refusal, bfloat16 planning
choosing float32's elites with a trained model, and the precision recorded in the outputs."""

import numpy as np
import pandas as pd
import pytest
import torch
from paper_config import dynamics, planner, training
from workflow_runs import REPO, SMOKE

import hpm.training.loop as loop
from hpm import cli, envs, precision
from hpm.config import ConfigError, load_config
from hpm.data.transitions import TransitionSet
from hpm.evaluation.returns import evaluate_returns
from hpm.interaction import collect_random_episodes
from hpm.methods import Dims
from hpm.planning.rollouts import ModelRollout
from hpm.world import WorldModel, save_world

SKYLAKE = {"fpu", "avx2", "avx512f", "avx512bw", "avx512vl"}  # AVX-512 without bfloat16
SAPPHIRE_RAPIDS = SKYLAKE | {"avx512_bf16", "amx_bf16", "amx_tile"}
NATIVE_HERE = precision.cpu_bfloat16_problem(precision.cpu_flags()) is None


def test_cpu_flags_are_read_from_cpuinfo(tmp_path):
    cpuinfo = tmp_path / "cpuinfo"
    cpuinfo.write_text("processor\t: 0\nmodel name\t: Xeon\nflags\t\t: fpu avx512f amx_bf16 avx512_bf16\n\n"
                       "processor\t: 1\nflags\t\t: fpu avx512f amx_bf16 avx512_bf16\n")
    assert precision.cpu_flags(cpuinfo) == {"fpu", "avx512f", "amx_bf16", "avx512_bf16"}
    assert precision.cpu_flags(tmp_path / "missing") == set()


def test_auto_and_bfloat16_follow_the_cpu_flags(monkeypatch):
    monkeypatch.setattr(precision, "torch_has_bfloat16_path", lambda: True)  # as on the simulated CPUs
    assert precision.resolve_precision("float32", "cpu", flags=SAPPHIRE_RAPIDS) == torch.float32
    assert precision.resolve_precision("auto", "cpu", flags=SKYLAKE) == torch.float32
    assert precision.resolve_precision("auto", "cpu", flags=SAPPHIRE_RAPIDS) == torch.bfloat16
    assert precision.resolve_precision("bfloat16", "cpu", flags={"avx512_bf16"}) == torch.bfloat16
    with pytest.raises(ValueError, match="config key 'planner.precision': 'bfloat16' asked for, but this CPU has "
                                         "neither of the flags amx_bf16 nor avx512_bf16.*"
                                         "set planner.precision to float32"):
        precision.resolve_precision("bfloat16", "cpu", flags=SKYLAKE)
    with pytest.raises(ValueError, match="'half' is not one of auto, float32, bfloat16"):
        precision.resolve_precision("half", "cpu")
    # the flags without torch's oneDNN path (a torch build without it): auto is float32, bfloat16 refused
    monkeypatch.setattr(precision, "torch_has_bfloat16_path", lambda: False)
    assert precision.resolve_precision("auto", "cpu", flags=SAPPHIRE_RAPIDS) == torch.float32
    with pytest.raises(ValueError, match="this torch build reports no oneDNN bfloat16 path on this CPU"):
        precision.resolve_precision("bfloat16", "cpu", flags=SAPPHIRE_RAPIDS)


def test_explicit_bfloat16_is_refused_before_any_job_on_a_cpu_without_it(tmp_path, monkeypatch):
    overlay = tmp_path / "bf16.yaml"
    overlay.write_text("device: cpu\nplanner: {precision: bfloat16}\n")
    monkeypatch.setattr(precision, "cpu_flags", lambda cpuinfo=None: set(SKYLAKE))
    with pytest.raises(ConfigError, match="config key 'planner.precision': 'bfloat16' asked for, but this CPU"):
        load_config(REPO / "config.yaml", SMOKE, overlay)
    monkeypatch.setattr(precision, "cpu_flags", lambda cpuinfo=None: set(SAPPHIRE_RAPIDS))
    assert load_config(REPO / "config.yaml", SMOKE, overlay)["planner"]["precision"] == "bfloat16"
    # a CUDA device is the job's to check (torch knows the GPU); auto never fails
    overlay.write_text("device: cuda\nplanner: {precision: bfloat16}\n")
    monkeypatch.setattr(precision, "cpu_flags", lambda cpuinfo=None: set(SKYLAKE))
    load_config(REPO / "config.yaml", SMOKE, overlay)
    overlay.write_text("device: cpu\nplanner: {precision: auto}\n")
    load_config(REPO / "config.yaml", SMOKE, overlay)


@pytest.fixture(scope="module")
def trained_pendulum_world():
    """A small vanilla model fitted to random pendulum data: close enough to the true dynamics
    that its returns separate good and bad action sequences, as a planner's model does."""
    settings = [{"mass": 1.0, "length": 1.0}]
    data = [collect_random_episodes("pendulum", "train", s, 8, 100, 0) for s in settings]
    config = training(method="vanilla", method_kind="vanilla", seed=0, base_seed=0,
                      episode_length=100, train_settings=settings,
                      dynamics=dynamics(hidden=64, layers=3, ensemble_size=2), epochs=30, batch_size=64,
                      learning_rate=3e-3)
    torch.manual_seed(0)
    world = WorldModel(Dims(3, 1, 2, 10), "vanilla", {}, config.dynamics)
    optimizer = torch.optim.Adam(world.parameters(), lr=config.learning_rate)
    loop.fit(world, optimizer, TransitionSet.from_episodes(data, 10), config, np.random.default_rng(0))
    return world.eval()


def test_the_bfloat16_copy_is_made_once_and_leaves_the_model_float32(trained_pendulum_world):
    dynamics = trained_pendulum_world.dynamics
    rollout = ModelRollout(dynamics, envs.env_class("pendulum").reward, 4, dtype=torch.bfloat16)
    assert rollout.dynamics is not dynamics and dynamics.net.layers[0].weight.dtype == torch.float32
    assert rollout.dynamics.net.layers[0].weight.dtype == torch.bfloat16
    assert rollout.dynamics.max_logvar.dtype == torch.float32  # the bounds, normalisers, states stay float32
    assert ModelRollout(dynamics, envs.env_class("pendulum").reward, 4).dynamics is dynamics
    obs, action = torch.randn(2, 7, 3), torch.rand(2, 7, 1) * 2 - 1
    mean16, logvar16 = rollout.dynamics(obs, action, obs[..., :0])
    mean32, logvar32 = dynamics(obs, action, obs[..., :0])
    assert mean16.dtype == logvar16.dtype == torch.float32
    torch.testing.assert_close(mean16, mean32, atol=0.05, rtol=0.05)


@pytest.mark.skipif(not precision.torch_has_bfloat16_path(),
                    reason="torch has no oneDNN bfloat16 path on this CPU (AVX2 only), so the planner never runs "
                           "in bfloat16 here and PyTorch's generic bfloat16 kernels are not what it would use")
def test_bfloat16_planning_chooses_float32s_elites(trained_pendulum_world):
    """One CEM evaluation with a trained model: the elites' returns within bfloat16's rounding,
    and the same 20 elites of 200 candidates (in either order) except where two candidates' float32
    returns lie within twice that rounding of the cut (a near tie that either precision may break:
    on an AVX512-BF16 CPU, candidates 0.12 apart at the 20th and 21st place swapped)."""
    reward = envs.env_class("pendulum").reward
    rollouts = {dtype: ModelRollout(trained_pendulum_world.dynamics, reward, 4, dtype=dtype)
                for dtype in (torch.float32, torch.bfloat16)}
    generator = torch.Generator().manual_seed(0)
    obs = torch.tensor([[np.cos(3.0), np.sin(3.0), 0.0], [np.cos(1.0), np.sin(1.0), -1.0]], dtype=torch.float32)
    actions = torch.rand(2, 200, 15, 1, generator=generator) * 2 - 1
    values = {dtype: rollout.returns(obs, actions, obs[:, :0], [torch.Generator().manual_seed(s) for s in (1, 2)])
              for dtype, rollout in rollouts.items()}
    spread = values[torch.float32].std()
    rounding = (values[torch.bfloat16] - values[torch.float32]).abs().max()
    assert rounding < 0.02 * spread
    for problem in range(2):
        elites = {dtype: set(v[problem].topk(20).indices.tolist()) for dtype, v in values.items()}
        assert len(elites[torch.float32] & elites[torch.bfloat16]) >= 18
        cut = values[torch.float32][problem].topk(20).values[-1]
        swapped = sorted(elites[torch.float32] ^ elites[torch.bfloat16])
        assert ((values[torch.float32][problem, swapped] - cut).abs() <= 2 * rounding).all(), swapped


def test_returns_and_training_logs_record_the_planner_precision(tmp_path, trained_pendulum_world, capsys):
    spec = dict(env_name="pendulum", method="vanilla", seed=0, base_seed=0,
                splits={"test": [{"mass": 1.0, "length": 1.0}]}, episodes_per_setting=1, episode_length=3,
                planner=planner(horizon=3, population=10, elites=2, iterations=1), history_length=10, particles=2)
    table = evaluate_returns(world=trained_pendulum_world, planner_dtype=torch.bfloat16, **spec)
    assert set(table["planner_precision"]) == {"bfloat16"}
    # the true dynamics: the simulator backend, no world
    assert set(evaluate_returns(backend="simulator", **spec)["planner_precision"]) == {"simulator"}
    settings = [{"mass": 1.0, "length": 1.0}]
    config = training(method="vanilla", method_kind="vanilla", seed=0, base_seed=0,
                      episode_length=12, train_settings=settings,
                      dynamics=dynamics(hidden=16, layers=1, ensemble_size=2), iterations=2, epochs=1,
                      batch_size=16, episodes_per_iteration=1, particles=2,
                      planner=planner(horizon=3, population=10, elites=2, iterations=1))
    data = [collect_random_episodes("pendulum", "train", s, 1, 12, 0) for s in settings]
    loop.train(config, data, tmp_path / "run", planner_dtype=torch.bfloat16)
    log = pd.read_csv(tmp_path / "run" / "log.csv")
    assert log["planner_precision"].fillna("").tolist() == ["", "bfloat16"]  # iteration 0 plans nothing


def test_the_job_says_its_precision_and_refuses_what_the_cpu_lacks(tmp_path, trained_pendulum_world, monkeypatch,
                                                                    capsys):
    config = training(method="vanilla", method_kind="vanilla", seed=0, base_seed=0,
                      episode_length=2, train_settings=[{"mass": 1.0, "length": 1.0}],
                      dynamics=trained_pendulum_world.dynamics.config)
    save_world(trained_pendulum_world, config, tmp_path / "model.pt")
    spec = ('{"env_name": "pendulum", "method": "vanilla", "seed": 0, "base_seed": 0, "backend": "model", '
            '"splits": {"test": [{"mass": 1.0, "length": 1.0}]}, "episodes_per_setting": 1, "episode_length": 2, '
            '"planner": {"kind": "cem", "horizon": 2, "population": 8, "elites": 2, "iterations": 1, "alpha": 0.1, '
            '"init_var": 0.25}, '
            '"history_length": 10, "particles": 2}')
    args = ["returns", "--spec", spec, "--model", str(tmp_path / "model.pt"), "--device", "cpu"]
    assert cli.main(args + ["--out", str(tmp_path / "returns.csv"), "--precision", "auto"]) == 0
    expected = "bfloat16" if NATIVE_HERE else "float32"
    assert f"planner precision: {expected} (asked: auto, device: cpu)" in capsys.readouterr().out
    assert set(pd.read_csv(tmp_path / "returns.csv")["planner_precision"]) == {expected}
    monkeypatch.setattr(precision, "cpu_flags", lambda cpuinfo=None: set(SKYLAKE))
    assert cli.main(args + ["--out", str(tmp_path / "refused.csv"), "--precision", "bfloat16"]) == 2
    assert "config key 'planner.precision'" in capsys.readouterr().err
    assert not (tmp_path / "refused.csv").exists()
