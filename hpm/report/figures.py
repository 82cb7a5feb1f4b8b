"""The paper's figures from the evaluation tables (matplotlib, PNG and PDF):
PCA of z (Fig. 3, 7-10), test returns (Fig. 4), the k and similarity ablations (Fig. 5),
prediction errors (Fig. 6), and learning curves over training iterations."""

from __future__ import annotations

import re
from collections.abc import Mapping
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from hpm import artifacts, catalog  # noqa: E402
from hpm.io import atomic_path  # noqa: E402
from hpm.report import paper  # noqa: E402
from hpm.settings import EVALUATION_SPLITS  # noqa: E402

METHOD_ORDER = [catalog.RANDOM, *catalog.KINDS]  # other entries (variants) follow, by name
PCA_METHODS = paper.TABLE3_METHODS  # the paper's Figure 3 shows Table 3's methods, in its order
PCA_TITLES = {"tmcl": "TMCL", "cadm": "CaDM", "ria": "RIA", "hpm": "HPM"}
SPLIT_LABELS = {"heldout": "training settings (held out)", "test": "test settings"}
# Above this many settings in a row (the grid's 121 and 64) a colour bar replaces the legend.
PCA_LEGEND_SETTINGS = 20


def ordered(methods) -> list[str]:
    methods = list(dict.fromkeys(methods))
    known = [m for m in METHOD_ORDER if m in methods]
    return known + sorted(m for m in methods if m not in known)


def save(fig, stem: Path) -> list[Path]:
    fig.tight_layout()
    written = []
    for ext in artifacts.FIGURE_FORMATS:
        path = stem.with_suffix(f".{ext}")
        with atomic_path(path) as tmp:
            fig.savefig(tmp, format=ext, dpi=120, bbox_inches="tight")
        written.append(path)
    plt.close(fig)
    return written


def _factors(setting: str) -> tuple[float, ...]:
    """The scale factors in a setting id (mass1.5_damping0.8 -> (1.5, 0.8)), for colour order."""
    return tuple(float(value) for value in re.findall(r"[a-z]+([0-9.]+)", setting))


def _empty(ax, text):
    ax.text(0.5, 0.5, text, ha="center", va="center", transform=ax.transAxes)
    ax.set_xticks([]), ax.set_yticks([])


def _nothing_to_draw(stem: Path, text: str) -> list[Path]:
    """A figure that says why it is empty (a run set with no rows for it), in place of one
    subplot per env of none."""
    fig, ax = plt.subplots(figsize=(4.5, 3.5))
    _empty(ax, text)
    return save(fig, stem)


def pca_figure(pca: pd.DataFrame, env: str, stem: Path) -> list[Path]:
    """The paper's Figure 3 for one env: a column per method (TMCL, CaDM, RIA, HPM), the
    held-out episodes of the training settings in the first row and the test settings in
    the second; one seed (each method's lowest); colour: setting."""
    part = pca[(pca["env"] == env) & pca["method"].isin(PCA_METHODS)]
    if part.empty:
        raise ValueError(f"env {env!r} has no embeddings (pca.csv) of {', '.join(PCA_METHODS)} to plot: they did "
                         f"not run there, or its embeddings and clustering jobs have not")
    splits = list(EVALUATION_SPLITS)
    fig, axes = plt.subplots(len(splits), len(PCA_METHODS), figsize=(3.2 * len(PCA_METHODS), 5.6), squeeze=False)
    for col, method in enumerate(PCA_METHODS):
        runs = part[part["method"] == method]
        seed = runs["seed"].min() if len(runs) else None
        for row, split in enumerate(splits):
            ax = axes[row, col]
            points = runs[(runs["seed"] == seed) & (runs["split"] == split)]
            if points.empty:
                _empty(ax, "not run")
            else:
                settings = sorted(points["setting"].unique(), key=_factors)
                colours = plt.cm.viridis(np.linspace(0, 1, len(settings)))
                for setting, colour in zip(settings, colours, strict=True):
                    sel = points[points["setting"] == setting]
                    ax.scatter(sel["pc1"], sel["pc2"], s=6, color=colour, label=setting)
            label = SPLIT_LABELS[split]
            ax.set_title(f"{PCA_TITLES[method]}, {label}" + (f", seed {seed}" if seed is not None else ""), fontsize=7)
            ax.tick_params(labelsize=6)
    for row in range(len(splits)):  # one legend per row, right of the last panel that has points
        drawn = [ax for ax in axes[row] if ax.collections]
        if not drawn:
            continue
        _, names = drawn[-1].get_legend_handles_labels()
        if len(names) <= PCA_LEGEND_SETTINGS:
            drawn[-1].legend(fontsize=5, markerscale=2, loc="center left", bbox_to_anchor=(1.0, 0.5))
        else:
            scale = matplotlib.cm.ScalarMappable(matplotlib.colors.Normalize(0, len(names) - 1), plt.cm.viridis)
            bar = fig.colorbar(scale, cax=drawn[-1].inset_axes([1.04, 0.0, 0.04, 1.0]), ticks=[0, len(names) - 1])
            bar.ax.set_yticklabels([names[0], names[-1]], fontsize=5)
            bar.set_label(f"{len(names)} settings, in order of their factors", fontsize=6)
    fig.suptitle(f"{env}: PCA of the learned z, coloured by setting")
    return save(fig, stem)


def _draw_intervals(ax, x, means: np.ndarray, rows: pd.DataFrame, colour="black") -> tuple[np.ndarray, np.ndarray]:
    """95% error bars at `x` from `rows`' ci_low / ci_high, only where an interval exists (one seed
    gives none: no bar rather than one of zero width); the extents below and above the means,
    NaN where there is no interval."""
    low, high = means - rows["ci_low"].to_numpy(), rows["ci_high"].to_numpy() - means
    shown = np.isfinite(low) & np.isfinite(high)
    if shown.any():
        ax.errorbar(np.asarray(x)[shown], means[shown], yerr=[low[shown], high[shown]], fmt="none", ecolor=colour,
                    capsize=3)
    return low, high


def returns_figure(summary: pd.DataFrame, stem: Path) -> list[Path]:
    """Mean test return per env and method with 95% CIs over seeds; random actions' and
    true_dynamics' mean returns as lines, on the bars' scale, and under each method the share it
    closes of the gap between those two, which is measured between their IQMs over settings
    (a non-physical setting can put true_dynamics' mean far above its IQM: the gap's top end).
    A method with one seed has no interval: its bar has no error bar and its label says so."""
    envs = list(dict.fromkeys(summary["env"]))
    if not envs:
        return _nothing_to_draw(stem, "no returns in the test settings\n(evaluation.return_splits)")
    fig, axes = plt.subplots(1, len(envs), figsize=(4.5 * len(envs), 3.8), squeeze=False)
    for ax, env in zip(axes[0], envs, strict=True):
        part = summary[(summary["env"] == env) & (summary["method"] != catalog.RANDOM)].set_index("method")
        methods = ordered(part.index)
        means = part.loc[methods, "mean"].to_numpy()
        ax.bar(range(len(methods)), means, color="tab:blue")
        low, high = _draw_intervals(ax, np.arange(len(methods)), means, part.loc[methods])
        random = summary[(summary["env"] == env) & (summary["method"] == catalog.RANDOM)]
        if len(random):
            ax.axhline(float(random["mean"].iloc[0]), color="grey", linestyle="--", label="random actions (mean)")
        clipped = _keep_learned_methods_readable(ax, methods, means, low, high, random["mean"].to_numpy())
        if "true_dynamics" in methods and not clipped:
            ax.axhline(means[methods.index("true_dynamics")], color="tab:green", linestyle=":",
                       label="true dynamics (mean)")
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7)
        gaps = part.loc[methods, "gap_closed"].to_numpy()
        seeds = part.loc[methods, "seeds"].to_numpy()
        labels = [(m if m == "true_dynamics" or not np.isfinite(g) else f"{m}\n{g:.0%}")
                  + ("\n1 seed" if n == 1 else "") for m, g, n in zip(methods, gaps, seeds, strict=True)]
        ax.set_xticks(range(len(methods)), labels, rotation=45, ha="right", fontsize=7)
        ax.set_title(env + (" (under each method: gap closed, between IQMs)" if np.isfinite(gaps).any() else ""),
                     fontsize=9)
        ax.set_ylabel("mean test return")
    return save(fig, stem)


def _keep_learned_methods_readable(ax, methods, means, low, high, references) -> bool:
    """Where true_dynamics' interval dwarfs the learned methods' (HalfCheetah's quick planner
    in the true simulator: returns in the thousands against tens), scale the axis to the learned
    methods and random actions, and write true_dynamics' value on its clipped bar; whether it did."""
    if "true_dynamics" not in methods:
        return False
    i = methods.index("true_dynamics")
    others = [j for j in range(len(methods)) if j != i and np.isfinite(means[j])]
    if not others or not np.isfinite(means[i]):
        return False
    has_interval = bool(np.isfinite(low[i]) and np.isfinite(high[i]))
    low, high = np.nan_to_num(low), np.nan_to_num(high)  # no interval: the mean alone
    ends = np.concatenate([means[others] - low[others], means[others] + high[others], np.asarray(references, float)])
    ends = ends[np.isfinite(ends)]
    lo, hi = ends.min(), ends.max()
    span = hi - lo if hi - lo > 1e-6 * max(1.0, abs(hi)) else max(1.0, abs(hi))
    if means[i] - low[i] >= lo - 3 * span and means[i] + high[i] <= hi + 3 * span:
        return False
    ax.set_ylim(lo - 0.15 * span, hi + 0.15 * span)
    above = means[i] > hi
    interval = f"\n[{means[i] - low[i]:.0f}, {means[i] + high[i]:.0f}]" if has_interval else ""
    ax.text(i, hi + 0.1 * span if above else lo - 0.1 * span, f"{means[i]:.0f}{interval}\noff scale",
            ha="center", va="top" if above else "bottom", fontsize=6,
            bbox={"facecolor": "white", "edgecolor": "none", "pad": 1})
    return True


def ablation_figure(summary: pd.DataFrame, stem: Path, ablations: Mapping[str, Mapping[str, str]]) -> list[Path]:
    """Left: pendulum test return against k (hpm is k = 3). Right: CDE against Euclidean similarity.
    `ablations`: the variants, hpm.pipeline.ablation_variants."""
    fig, (left, right) = plt.subplots(1, 2, figsize=(9, 3.5))
    table = summary.set_index(["env", "method"])
    k_methods = dict(sorted((int(k), name) for k, name in ablations["top_k"].items()))
    (k_env,) = paper.CLAIM_ENVS["k_above_1_beats_k1"]
    ks = [k for k, m in k_methods.items() if (k_env, m) in table.index]
    if ks:
        rows = table.loc[[(k_env, k_methods[k]) for k in ks]]
        means = rows["mean"].to_numpy()
        (line,) = left.plot(ks, means, marker="o")
        _draw_intervals(left, ks, means, rows, colour=line.get_color())
        if (k_env, "cadm") in table.index:
            left.axhline(float(table.loc[(k_env, "cadm"), "mean"]), color="grey", linestyle="--", label="cadm")
            left.legend(fontsize=7)
        left.set_xticks(ks)
        left.set_xlabel("k (trajectory prototypes per environment prototype)")
        left.set_ylabel("mean test return")
    else:
        _empty(left, "k ablation not run")
    left.set_title("pendulum: sensitivity to k")
    similarity = [(ablations["similarity"].get(value), label) for value, label in (("cde", "CDE"),
                                                                                   ("euclidean", "Euclidean"))]
    envs = [env for env in paper.CLAIM_ENVS["cde_beats_euclidean"]
            if all((env, method) in table.index for method, _ in similarity)]
    if envs:
        width = 0.35
        for offset, (method, label) in enumerate(similarity):
            rows = table.loc[[(env, method) for env in envs]]
            means = rows["mean"].to_numpy()
            x = np.arange(len(envs)) + (offset - 0.5) * width
            right.bar(x, means, width, label=label)
            _draw_intervals(right, x, means, rows)
        right.set_xticks(range(len(envs)), envs)
        right.legend(fontsize=7)
        right.set_ylabel("mean test return")
    else:
        _empty(right, "similarity ablation not run")
    right.set_title("similarity measure")
    return save(fig, stem)


def prediction_figure(prediction: pd.DataFrame, stem: Path) -> list[Path]:
    """Normalised MSE against the open-loop horizon, per method: training settings solid, test dashed."""
    envs = list(dict.fromkeys(prediction["env"]))
    if not envs:
        return _nothing_to_draw(stem, "no prediction errors\n(no run learns a model)")
    fig, axes = plt.subplots(1, len(envs), figsize=(4.5 * len(envs), 3.5), squeeze=False)
    for ax, env in zip(axes[0], envs, strict=True):
        part = prediction[prediction["env"] == env]
        for i, method in enumerate(ordered(part["method"])):
            colour = plt.cm.tab10(i % 10)
            for split, style in (("heldout", "-"), ("test", "--")):
                line = part[(part["method"] == method) & (part["split"] == split)].sort_values("horizon")
                if len(line):
                    ax.plot(line["horizon"], line["mean"], style, color=colour, marker=".",
                            label=method if split == "heldout" else None)
        ax.set_yscale("log")
        ax.set_xlabel("horizon (steps, open loop)")
        ax.set_ylabel("MSE / obs std^2")
        ax.set_title(f"{env} (solid: training settings, dashed: test)", fontsize=8)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=6)
    return save(fig, stem)


def learning_curves_figure(logs: pd.DataFrame, stem: Path) -> list[Path]:
    """Mean training return (MPC episodes in training settings) per iteration, mean over seeds."""
    envs = list(dict.fromkeys(logs["env"])) if "env" in logs else []
    if not envs:
        return _nothing_to_draw(stem, "no training logs")
    fig, axes = plt.subplots(1, len(envs), figsize=(4.5 * len(envs), 3.5), squeeze=False)
    for ax, env in zip(axes[0], envs, strict=True):
        part = logs[(logs["env"] == env) & logs["train_return"].notna()]
        for i, method in enumerate(ordered(part["method"])):
            curve = part[part["method"] == method].groupby("iteration")["train_return"].mean()
            ax.plot(curve.index, curve.to_numpy(), marker=".", color=plt.cm.tab10(i % 10), label=method)
        ax.set_xlabel("iteration")
        ax.set_ylabel("training return")
        ax.set_title(env)
        ax.legend(fontsize=6)
    return save(fig, stem)


def read_logs(paths) -> pd.DataFrame:
    """Per-iteration training logs with env, method and seed from their run-directory paths."""
    tables = []
    for path in paths:
        run = artifacts.parse(artifacts.TRAINING_LOG, path)
        tables.append(pd.read_csv(path).assign(env=run["env"], method=run["method"], seed=int(run["seed"])))
    return pd.concat(tables, ignore_index=True)


def write_all_figures(returns_summary: pd.DataFrame, prediction_summary: pd.DataFrame, pca: pd.DataFrame,
                      logs: pd.DataFrame, envs: list[str], ablations: Mapping[str, Mapping[str, str]],
                      out_dir: str | Path) -> None:
    out_dir = Path(out_dir)
    for env in envs:
        pca_figure(pca, env, out_dir / artifacts.pca_figure(env))
    drawn = {
        "returns": lambda stem: returns_figure(returns_summary, stem),
        "ablations": lambda stem: ablation_figure(returns_summary, stem, ablations),
        "prediction": lambda stem: prediction_figure(prediction_summary, stem),
        "learning_curves": lambda stem: learning_curves_figure(logs, stem),
    }
    for name in artifacts.REPORT_FIGURES:
        drawn[name](out_dir / name)
