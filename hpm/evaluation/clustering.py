"""How well z clusters by environment: k-means with k = number of settings, scored against the
true setting labels by ARI, AMI and V-measure (the paper's Table 3), and 2-D PCA coordinates
for the figures (the paper's Figures 3 and 7-10). scikit-learn does the work."""

from __future__ import annotations

import numpy as np
import pandas as pd
from sklearn.cluster import KMeans
from sklearn.decomposition import PCA
from sklearn.metrics import adjusted_mutual_info_score, adjusted_rand_score, v_measure_score

METRICS = {"ari": adjusted_rand_score, "ami": adjusted_mutual_info_score, "v_measure": v_measure_score}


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


def evaluate_clustering(embeddings: pd.DataFrame, seed: int = 0) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Scores (one row per split) and PCA coordinates (one row per embedded step)."""
    columns = z_columns(embeddings)
    if not columns:
        raise ValueError("the embeddings table has no z columns (z0, z1, ...)")
    keys = ["env", "method", "seed"]
    scores, coordinates = [], []
    for split, part in embeddings.groupby("split", sort=False):
        z = part[columns].to_numpy(dtype=np.float64)
        if not np.isfinite(z).all():
            raise ValueError(f"split {split!r}: the embeddings hold NaN or inf")
        labels = part["setting"].to_numpy()
        scores.append({**part.iloc[0][keys].to_dict(), "split": split, "settings": len(np.unique(labels)),
                       "points": len(part), **cluster_scores(z, labels, seed)})
        pc = pca_coordinates(z)
        coordinates.append(part[keys + ["split", "setting", "trajectory", "timestep"]].assign(pc1=pc[:, 0], pc2=pc[:, 1]))
    return pd.DataFrame(scores), pd.concat(coordinates, ignore_index=True)
