"""The returns summary on small hand-made inputs, and the prediction-error stage on a known model."""

from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest
import torch

from hpm.evaluation.prediction import evaluate_prediction
from hpm.evaluation.returns import random_action_returns
from hpm.interaction import collect_random_episodes
from hpm.report.stats import mean_and_ci
from hpm.report.tables import prediction_table, returns_table


def rows(method, seed, values, split="test"):
    return [{"env": "pendulum", "method": method, "seed": seed, "split": split, "setting": f"s{i}", "episode": 0,
             "return": v} for i, v in enumerate(values)]


def test_summary_means_spread_and_gap():
    table = pd.DataFrame(
        rows("random", 0, [-1000, -1200])
        + rows("true_dynamics", 0, [-200, -200]) + rows("true_dynamics", 1, [-200, -200])
        + rows("oracle", 0, [-400, -600]) + rows("oracle", 1, [-300, -300])   # seed means -500, -300
        + rows("oracle", 0, [0, 0], split="heldout")                            # a row of its own
    )
    summary = returns_table(table).set_index(["split", "method"]).loc["test"]  # the report's, which hpm summary prints
    assert summary.loc["oracle", "mean"] == -400
    assert -500 <= summary.loc["oracle", "ci_low"] < -400 < summary.loc["oracle", "ci_high"] <= -300  # seed means
    assert summary.loc["oracle", "seeds"] == 2
    # random -1100, true -200 (the IQM of two settings is their mean): oracle closes (-400 + 1100) / 900
    assert summary.loc["oracle", "gap_closed"] == pytest.approx(700 / 900)


def test_random_action_returns_sum_each_episode():
    data = collect_random_episodes("pendulum", "test", {"mass": 1.5, "length": 1.5}, 2, 30, 0)
    table = random_action_returns([data])
    assert list(table["episode"]) == [0, 1] and set(table["method"]) == {"random"} and set(table["split"]) == {"test"}
    heldout = collect_random_episodes("pendulum", "heldout", {"mass": 1.0, "length": 1.0}, 1, 30, 0)
    assert set(random_action_returns([heldout])["split"]) == {"heldout"}  # held-out episodes, training settings
    np.testing.assert_allclose(table["return"], [data.rewards[:30].sum(), data.rewards[30:].sum()])


def test_stage_times_add_up_benchmark_files(tmp_path):
    from hpm.evaluation.summary import stage_times

    for stage, name, seconds in [("train", "a", 10.0), ("train", "b", 30.0), ("returns", "a", 5.0)]:
        path = tmp_path / "benchmarks" / stage / "pendulum" / "m" / f"{name}.tsv"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(f"s\th:m:s\n{seconds}\t0:00:10\n")
    for env in ("pendulum", "pendulum_x"):  # one job per env; another name's file is not pendulum's
        (tmp_path / "benchmarks" / "random_returns").mkdir(parents=True, exist_ok=True)
        (tmp_path / "benchmarks" / "random_returns" / f"{env}.tsv").write_text("s\th:m:s\n2.5\t0:00:02\n")
    table = stage_times(tmp_path, "pendulum").set_index("stage")
    assert table.loc["random_returns", "jobs"] == 1 and table.loc["random_returns", "total_s"] == 2.5
    assert (table.loc["train", "jobs"] == 2 and table.loc["train", "total_s"] == 40
            and table.loc["train", "mean_s"] == 20)
    assert table.loc["returns", "total_s"] == 5
    with pytest.raises(FileNotFoundError, match="no benchmark files for 'ant'"):
        stage_times(tmp_path, "ant")


def test_method_times_per_method_from_benchmark_files(tmp_path):
    from hpm.evaluation.summary import method_times

    for method, seed, seconds in [("hpm", 0, 100.0), ("hpm", 1, 140.0), ("ria", 0, 90.0)]:
        path = tmp_path / "benchmarks" / "train" / "pendulum" / method / f"seed{seed}.tsv"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(f"s\th:m:s\n{seconds}\t0:01:40\n")
    table = method_times(tmp_path, "pendulum").set_index("method")
    assert table.loc["hpm", "seeds"] == 2 and table.loc["hpm", "mean_s"] == 120 and table.loc["hpm", "max_s"] == 140
    assert table.loc["ria", "mean_s"] == 90


class PersistenceWorld:
    """A known model: the next state is the current one. `normalizer_std` stands for the
    normaliser a run fits on its own data, which the prediction error must not depend on."""

    def __init__(self, normalizer_std):
        self.dynamics = SimpleNamespace(obs_normalizer=SimpleNamespace(std=torch.as_tensor(normalizer_std)),
                                        ensemble_size=2, predict_next=lambda obs, action, z: obs)

    def online_context(self, observations, histories, log_factors):
        return torch.zeros(len(observations), 1)


def test_prediction_error_is_scaled_by_the_heldout_data_not_by_the_models_normaliser():
    heldout = [collect_random_episodes("pendulum", "heldout", {"mass": f, "length": f}, 2, 30, 0) for f in (1.0, 1.2)]
    test = [collect_random_episodes("pendulum", "test", {"mass": 1.6, "length": 1.6}, 1, 30, 0)]
    splits = {"heldout": heldout, "test": test}
    tables = [evaluate_prediction("pendulum", "vanilla", 0, PersistenceWorld(std), splits, [1, 2], 1)
              for std in ([1.0, 1.0, 1.0], [0.1, 5.0, 2.0])]
    pd.testing.assert_frame_equal(*tables)  # two runs' normalisers, the same predictions: the same scores
    scale = np.concatenate([f.observations for f in heldout]).std(0, ddof=1)  # every split: the training settings'
    for split, files in splits.items():
        for data, (_, row) in zip(files, tables[0].query(f"split == '{split}' and horizon == 1").iterrows(),
                                  strict=True):
            error = data.next_observations - data.observations  # persistence: the next state is the current one
            assert row["mse"] == pytest.approx((error**2).mean(), rel=1e-5)
            assert row["mse_normalized"] == pytest.approx(((error / scale) ** 2).mean(), rel=1e-5)
    with pytest.raises(ValueError, match="heldout"):
        evaluate_prediction("pendulum", "vanilla", 0, PersistenceWorld([1.0] * 3), {"test": test}, [1], 1)


def test_a_diverged_seed_leaves_the_mean_without_an_interval():
    assert mean_and_ci([1.0, 2.0, np.inf])["mean"] == np.inf
    assert np.isnan(mean_and_ci([1.0, 2.0, np.inf])["ci_low"])  # not the interval of the two finite seeds
    errors = pd.DataFrame([{"env": "pendulum", "method": "hpm", "seed": seed, "split": "test", "setting": setting,
                            "horizon": 10, "mse_normalized": value}
                           for seed, values in enumerate([(1.0, 1.1), (1.2, 1.0), (1.1, np.nan)])
                           for setting, value in zip("ab", values, strict=True)])
    row = prediction_table(errors).iloc[0]  # seed 2 has no error in setting b: no mean over a alone
    assert np.isnan(row["mean"]) and np.isnan(row["ci_low"]) and row["seeds"] == 3
