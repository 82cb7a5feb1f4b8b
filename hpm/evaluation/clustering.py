"""How well z tells the environments apart, per (env, method, seed, split), scikit-learn throughout:

- k-means (k = number of settings) on every embedded step's z, scored against the true
  setting by ARI, AMI and V-measure (the paper's Table 3);
- the same on each held-out episode's mean z (`*_episode`): the step-to-step noise of z
  averages out, what is left is how far apart the settings' z lie;
- a 5-fold logistic-regression accuracy of the setting from z (`logreg_accuracy`), in folds
  of whole episodes, so that no episode is on both sides (NaN with one episode per setting);
- the R^2 of a linear fit of the log scale factors from z (`log_factor_r2`): whether z
  orders the physics, whatever the clusters' shape;

and 2-D PCA coordinates for the figures (the paper's Figures 3 and 7-10).
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from sklearn.cluster import KMeans
from sklearn.decomposition import PCA
from sklearn.linear_model import LinearRegression, LogisticRegression
from sklearn.metrics import adjusted_mutual_info_score, adjusted_rand_score, v_measure_score
from sklearn.model_selection import StratifiedGroupKFold, cross_val_score
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

from hpm.settings import EVALUATION_SPLITS, parse_setting_id

METRICS = {"ari": adjusted_rand_score, "ami": adjusted_mutual_info_score, "v_measure": v_measure_score}
FOLDS = 5
# Every score column of the clustering stage's output, in order (the report's tables read them).
SCORE_COLUMNS = (*METRICS, *(f"{m}_episode" for m in METRICS), "logreg_accuracy", "log_factor_r2")


def z_columns(table: pd.DataFrame) -> list[str]:
    return [c for c in table.columns if c.startswith("z") and c[1:].isdigit()]


def cluster_scores(z: np.ndarray, labels: np.ndarray, seed: int = 0) -> dict[str, float]:
    """k-means (k = number of distinct labels, 10 restarts) on z, scored against `labels`."""
    k = len(np.unique(labels))
    if len(z) < k:
        raise ValueError(f"{len(z)} embeddings cannot form {k} clusters")
    assigned = KMeans(n_clusters=k, n_init=10, random_state=seed).fit_predict(z)
    return {name: float(metric(labels, assigned)) for name, metric in METRICS.items()}


def pca_coordinates(z: np.ndarray) -> np.ndarray:
    """(n, 2) first two principal components (the second is 0 when z has one dimension)."""
    components = min(2, z.shape[1], len(z))
    coords = PCA(n_components=components).fit_transform(z)
    return np.pad(coords, ((0, 0), (0, 2 - components)))


def episode_means(z: np.ndarray, labels: np.ndarray, trajectories: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each episode's mean z (one row per (setting, trajectory), in order of appearance) and its setting."""
    means = pd.DataFrame(z).groupby([np.asarray(labels), np.asarray(trajectories)], sort=False).mean()
    return means.to_numpy(), means.index.get_level_values(0).to_numpy()


def episode_cluster_scores(z, labels, trajectories, seed: int = 0) -> dict[str, float]:
    """cluster_scores on the episodes' mean z; NaN where a setting has a single episode (k-means
    on one point per cluster scores 1 whatever z is)."""
    means, episode_labels = episode_means(z, labels, trajectories)
    if pd.Series(episode_labels).value_counts().min() < 2:
        return {f"{name}_episode": float("nan") for name in METRICS}
    return {f"{name}_episode": value for name, value in cluster_scores(means, episode_labels, seed).items()}


def logistic_accuracy(z, labels, trajectories, seed: int = 0) -> float:
    """Mean held-out accuracy of a logistic regression of the setting from (standardised) z, in
    up to FOLDS folds of whole episodes (no episode on both sides: steps of one episode share
    its quirks); NaN where a setting has fewer than two episodes."""
    episodes = pd.DataFrame({"label": labels, "trajectory": trajectories}).drop_duplicates()
    per_setting = int(episodes["label"].value_counts().min())
    if per_setting < 2:
        return float("nan")
    folds = StratifiedGroupKFold(n_splits=min(FOLDS, per_setting), shuffle=True, random_state=seed)
    model = make_pipeline(StandardScaler(), LogisticRegression(max_iter=2000))
    return float(cross_val_score(model, z, labels, groups=trajectories, cv=folds).mean())


def log_factor_r2(z: np.ndarray, labels: np.ndarray) -> float:
    """R^2 (averaged over the parameters) of a least-squares linear fit of the log scale factors from z."""
    log_factors = np.log([list(parse_setting_id(label).values()) for label in labels])
    return float(LinearRegression().fit(z, log_factors).score(z, log_factors))


def evaluate_clustering(embeddings: pd.DataFrame, seed: int = 0) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Scores (one row per split, SCORE_COLUMNS) and PCA coordinates (one row per embedded step)."""
    columns = z_columns(embeddings)
    if not columns:
        raise ValueError("the embeddings table has no z columns (z0, z1, ...)")
    unknown = sorted(set(embeddings["split"]) - set(EVALUATION_SPLITS))
    if unknown:
        raise ValueError(f"the embeddings table has unknown split(s) {', '.join(map(repr, unknown))} "
                         f"(known: {', '.join(EVALUATION_SPLITS)})")
    keys = ["env", "method", "seed"]
    scores, coordinates = [], []
    for split, part in embeddings.groupby("split", sort=False):
        z = part[columns].to_numpy(dtype=np.float64)
        if not np.isfinite(z).all():
            raise ValueError(f"split {split!r}: the embeddings hold NaN or inf")
        labels, trajectories = part["setting"].to_numpy(), part["trajectory"].to_numpy()
        settings = len(np.unique(labels))
        if settings < 2:
            raise ValueError(f"split {split!r}: the embeddings come from one setting ({labels[0]}); clustering "
                             f"scores need two or more (k-means with one cluster scores 1 whatever z is)")
        scores.append({**part.iloc[0][keys].to_dict(), "split": split, "settings": settings,
                       "points": len(part), "episodes": len(part.groupby(["setting", "trajectory"])),
                       **cluster_scores(z, labels, seed), **episode_cluster_scores(z, labels, trajectories, seed),
                       "logreg_accuracy": logistic_accuracy(z, labels, trajectories, seed),
                       "log_factor_r2": log_factor_r2(z, labels)})
        pc = pca_coordinates(z)
        coordinates.append(part[keys + ["split", "setting", "trajectory", "timestep"]]
                           .assign(pc1=pc[:, 0], pc2=pc[:, 1]))
    return pd.DataFrame(scores), pd.concat(coordinates, ignore_index=True)
