"""The report: every table, the claims' verdicts and every figure, from the evaluation CSVs
(what `hpm report` writes; the names and formats: hpm.artifacts)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import pandas as pd

from hpm.report import claims, figures, tables


def write_report(returns: pd.DataFrame, prediction: pd.DataFrame, scores: pd.DataFrame, pca: pd.DataFrame,
                 logs: pd.DataFrame, envs: Sequence[str], ablations: Mapping[str, Mapping[str, str]],
                 tables_dir: str | Path, figures_dir: str | Path) -> None:
    """`returns`: the methods' and the random actions' returns rows; `scores`: clustering rows
    (tables.no_scores() where no run has a z); `ablations`: Figure 5's variants
    (hpm.pipeline.ablation_variants); `envs`: the envs that get a PCA figure."""
    tables_dir = Path(tables_dir)
    clustering = tables.clustering_table(scores)
    summary = tables.returns_table(returns)
    prediction_summary = tables.prediction_table(prediction)
    tables.write_table(clustering, tables_dir, "clustering", tables.clustering_markdown(clustering))
    tables.write_table(summary, tables_dir, "returns", tables.returns_markdown(summary))
    tables.write_table(tables.returns_by_setting(returns), tables_dir, "returns_by_setting")
    tables.write_table(prediction_summary, tables_dir, "prediction")
    comparison = tables.paper_vs_measured(clustering)
    tables.write_table(comparison, tables_dir, "paper_vs_measured", tables.paper_vs_measured_markdown(comparison))
    tables.write_table(tables.table3_layout(comparison), tables_dir, "table3")
    tables.write_table(claims.claims(summary, clustering, ablations), tables_dir, "claims")
    figures.write_all_figures(tables.test_returns(summary), prediction_summary, pca, logs, list(envs), ablations,
                              figures_dir)
