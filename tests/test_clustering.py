"""The embeddings and clustering stages: scores of known embeddings, PCA, and the stage CLIs."""

import numpy as np
import pandas as pd
import pytest
from paper_config import dynamics

from hpm.cli import main
from hpm.evaluation.clustering import SCORE_COLUMNS, cluster_scores, episode_means, evaluate_clustering, pca_coordinates
from hpm.evaluation.embeddings import evaluate_embeddings
from hpm.interaction import collect_random_episodes
from hpm.methods import Dims
from hpm.world import WorldModel


def synthetic(perfect: bool, clusters=4, per_cluster=50, dim=6, seed=0):
    rng = np.random.default_rng(seed)
    labels = np.repeat([f"mass{0.5 + 0.25 * i:g}" for i in range(clusters)], per_cluster)
    centres = rng.normal(scale=10.0, size=(clusters, dim))
    if perfect:
        z = centres[np.repeat(np.arange(clusters), per_cluster)] + rng.normal(scale=0.1, size=(len(labels), dim))
    else:
        z = rng.normal(size=(len(labels), dim))
    return z, labels


def test_perfect_embedding_scores_one_and_random_scores_near_zero():
    z, labels = synthetic(perfect=True)
    assert cluster_scores(z, labels) == pytest.approx({"ari": 1.0, "ami": 1.0, "v_measure": 1.0})
    z, labels = synthetic(perfect=False)
    scores = cluster_scores(z, labels)
    assert abs(scores["ari"]) < 0.05 and abs(scores["ami"]) < 0.05
    assert scores["v_measure"] < 0.1


def test_two_merged_clusters_score_in_between():
    z, labels = synthetic(perfect=True)
    z[labels == "mass0.75"] = z[labels == "mass0.5"]  # two settings indistinguishable
    scores = cluster_scores(z, labels)
    assert 0.4 < scores["ari"] < 0.95


def test_clustering_table_per_split_and_pca():
    parts = []
    for split, perfect in (("heldout", True), ("test", False)):
        z, labels = synthetic(perfect, seed=1)
        table = pd.DataFrame(z, columns=[f"z{i}" for i in range(z.shape[1])])
        table.insert(0, "env", "pendulum"), table.insert(1, "method", "hpm"), table.insert(2, "seed", 3)
        table.insert(3, "split", split), table.insert(4, "setting", labels)
        table.insert(5, "trajectory", np.arange(len(z)) // 10), table.insert(6, "timestep", np.arange(len(z)))
        parts.append(table)
    scores, pca = evaluate_clustering(pd.concat(parts, ignore_index=True))
    scores = scores.set_index("split")
    assert scores.loc["heldout", "ari"] == pytest.approx(1.0)
    assert abs(scores.loc["test", "ari"]) < 0.05
    assert scores.loc["heldout", "settings"] == 4 and scores.loc["heldout", "points"] == 200
    assert list(pca.columns[-2:]) == ["pc1", "pc2"] and len(pca) == 400
    assert (pca["seed"] == 3).all()
    # PCA keeps the variance order, and a 1-D z gets pc2 = 0
    coords = pca_coordinates(np.c_[np.arange(10.0), 0.1 * np.sin(np.arange(10.0))])
    assert coords[:, 0].var() > coords[:, 1].var()
    assert np.all(pca_coordinates(np.arange(5.0)[:, None])[:, 1] == 0)


def test_non_finite_embeddings_are_refused_by_split():
    z, labels = synthetic(True)
    table = pd.DataFrame({"env": "pendulum", "method": "hpm", "seed": 0, "split": "test", "setting": labels,
                          "trajectory": 0, "timestep": 0, "z0": z[:, 0]})
    table.loc[3, "z0"] = np.nan
    with pytest.raises(ValueError, match="split 'test'.*NaN"):
        evaluate_clustering(table)


def test_oracle_embeddings_on_held_out_episodes_cluster_perfectly(tmp_path):
    """The embeddings stage on real episodes: the oracle's z is the true setting, so its
    clusters are exact; rows start once the history is full and follow the stride."""
    settings = [{"mass": 0.8, "length": 0.8}, {"mass": 1.2, "length": 1.2}, {"mass": 1.5, "length": 1.5}]
    files = [collect_random_episodes("pendulum", "test", s, 2, 30, 0) for s in settings]
    world = WorldModel(Dims(3, 1, 2, 10), "oracle", {}, dynamics(hidden=8, layers=1, ensemble_size=1))
    table = evaluate_embeddings("pendulum", "oracle", 0, world, {"test": files}, history_length=10, stride=5)
    assert sorted(table["timestep"].unique()) == [10, 15, 20, 25]
    assert len(table) == 3 * 2 * 4 and table["trajectory"].nunique() == 6
    assert np.allclose(table[["z0", "z1"]].to_numpy(), np.log(table["setting"].str.extract(r"mass([0-9.]+)")
                                                              .astype(float).to_numpy()).repeat(2, axis=1))
    scores, _ = evaluate_clustering(table)
    assert scores["ari"].iloc[0] == pytest.approx(1.0)


def test_clustering_cli_writes_both_tables(tmp_path):
    z, labels = synthetic(True)
    table = pd.DataFrame({"env": "pendulum", "method": "hpm", "seed": 0, "split": "heldout", "setting": labels,
                          "trajectory": 0, "timestep": 0, "z0": z[:, 0], "z1": z[:, 1]})
    table.to_csv(tmp_path / "embeddings.csv", index=False)
    assert main(["clustering", "--embeddings", str(tmp_path / "embeddings.csv"), "--out", str(tmp_path / "c.csv"),
                 "--pca-out", str(tmp_path / "p.csv")]) == 0
    assert pd.read_csv(tmp_path / "c.csv")["ari"].iloc[0] == pytest.approx(1.0)
    assert len(pd.read_csv(tmp_path / "p.csv")) == len(table)


def embedding_table(z, labels, trajectories, split="heldout"):
    table = pd.DataFrame(z, columns=[f"z{i}" for i in range(z.shape[1])])
    for position, (key, value) in enumerate({"env": "pendulum", "method": "hpm", "seed": 0, "split": split,
                                             "setting": labels, "trajectory": trajectories,
                                             "timestep": 0}.items()):
        table.insert(position, key, value)
    return table


def noisy_log_factor(noise, factors=(0.75, 0.85, 0.95, 1.05, 1.15, 1.25), episodes=6, steps=20, seed=0):
    """1-D z = log factor + per-step Gaussian noise: the settings' z overlap step by step, but an
    episode's mean (over `steps`) pins its setting down."""
    rng = np.random.default_rng(seed)
    labels = np.repeat([f"mass{f:g}" for f in factors], episodes * steps)
    trajectories = np.repeat(np.arange(len(factors) * episodes), steps)
    z = np.log(np.repeat(factors, episodes * steps))[:, None] + rng.normal(scale=noise, size=(len(labels), 1))
    return embedding_table(z, labels, trajectories)


def test_every_score_on_perfectly_separated_z_is_one():
    z, labels = synthetic(perfect=True, per_cluster=60)
    scores, _ = evaluate_clustering(embedding_table(z, labels, np.arange(len(z)) // 10))
    row = scores.iloc[0]
    assert row["episodes"] == 24
    for column in SCORE_COLUMNS[:-1]:
        assert row[column] == pytest.approx(1.0), column
    # four settings: a linear map of 6-D z fits their log factors up to the within-cluster noise
    assert row["log_factor_r2"] == pytest.approx(1.0, abs=1e-3)


def test_noisy_1d_z_orders_the_factors_and_its_episode_means_cluster():
    row = evaluate_clustering(noisy_log_factor(noise=0.1))[0].iloc[0]
    assert 0.1 < row["ari"] < 0.6  # neighbouring settings 0.1 apart in log factor blur step by step
    assert row["ari_episode"] > 0.85 and row["ami_episode"] > 0.9  # averaging 20 steps leaves noise 0.02
    assert 0.75 < row["log_factor_r2"] < 0.85  # var(log f) / (var(log f) + 0.1^2) = 0.80
    assert 0.3 < row["logreg_accuracy"] < 0.8


def test_random_z_scores_chance():
    rng = np.random.default_rng(1)
    table = noisy_log_factor(noise=0.1)
    table["z0"] = rng.normal(size=len(table))
    table["z1"] = rng.normal(size=len(table))
    row = evaluate_clustering(table)[0].iloc[0]
    assert abs(row["ari"]) < 0.05 and abs(row["ari_episode"]) < 0.1
    assert row["logreg_accuracy"] < 1 / 6 + 0.08
    assert row["log_factor_r2"] < 0.02


def test_episode_means_average_the_rows_of_each_episode():
    z = np.array([[1.0], [3.0], [10.0], [20.0], [5.0], [7.0]])
    labels = np.array(["mass1", "mass1", "mass2", "mass2", "mass1", "mass1"])
    trajectories = np.array([0, 0, 1, 1, 2, 2])
    means, episode_labels = episode_means(z, labels, trajectories)
    assert means[:, 0].tolist() == [2.0, 15.0, 6.0] and episode_labels.tolist() == ["mass1", "mass2", "mass1"]
    # the same trajectory number in two settings is two episodes
    means, _ = episode_means(z, labels, np.zeros(6, dtype=int))
    assert means[:, 0].tolist() == [4.0, 15.0]


def test_one_episode_per_setting_gives_no_episode_scores():
    z, labels = synthetic(perfect=True)
    row = evaluate_clustering(embedding_table(z, labels, np.zeros(len(z), dtype=int)))[0].iloc[0]
    assert np.isnan(row["ari_episode"]) and row["ari"] == pytest.approx(1.0)
    assert np.isnan(row["logreg_accuracy"])  # folds of steps would put one episode on both sides


def test_an_unknown_split_is_named():
    z, labels = synthetic(perfect=True)
    with pytest.raises(ValueError, match="unknown split\\(s\\) 'train' \\(known: heldout, test\\)"):
        evaluate_clustering(embedding_table(z, labels, np.zeros(len(z), dtype=int), split="train"))


def test_embeddings_of_one_setting_are_refused_rather_than_scored_one():
    z, labels = synthetic(perfect=False, clusters=1)
    with pytest.raises(ValueError, match="split 'heldout': the embeddings come from one setting \\(mass0.5\\)"):
        evaluate_clustering(embedding_table(z, labels, np.arange(len(z)) // 10))
