"""Command line of the pipeline's stages: ``python -m hpm <stage> ...``, one per Snakemake rule."""

from __future__ import annotations

import argparse
import json
import os
import sys

from hpm import artifacts
from hpm.settings import SPLIT_FACTORS, parse_setting_id

PRECISION_HELP = "the planner model's number format: auto, float32 or bfloat16 (config key 'planner.precision')"


def _collect(args: argparse.Namespace) -> None:
    from hpm.interaction import collect_random_episodes

    episodes = collect_random_episodes(
        args.env,
        args.split,
        parse_setting_id(args.setting),
        num_episodes=args.episodes,
        episode_length=args.episode_length,
        base_seed=args.base_seed,
    )
    episodes.save(args.out)
    print(f"wrote {len(episodes.rewards)} transitions ({episodes.num_episodes} episodes) to {args.out}")


def _train(args: argparse.Namespace) -> None:
    from hpm.data.episodes import Episodes
    from hpm.device import resolve_device
    from hpm.specs import TrainConfig
    from hpm.training.loop import train

    config = TrainConfig.from_dict(json.loads(args.spec))
    device = resolve_device(args.device)
    train(config, [Episodes.load(path) for path in args.data], args.run_dir, threads=args.threads,
          device=device, planner_dtype=_planner_dtype(args, device))


def _returns(args: argparse.Namespace) -> None:
    import torch

    from hpm.device import resolve_device
    from hpm.evaluation.returns import evaluate_returns
    from hpm.specs import CEMConfig
    from hpm.world import load_world

    torch.set_num_threads(args.threads)
    spec = json.loads(args.spec)
    spec["planner"] = CEMConfig(**spec["planner"])
    device = resolve_device(args.device)
    if spec["backend"] == "model":
        if not args.model:
            raise ValueError("the spec plans in a learned model (backend 'model'): give its file with --model")
        dtype = _planner_dtype(args, device)
        world = load_world(args.model, args.fingerprint)[0]
    else:  # the simulator (true_dynamics): no learned model, no precision to resolve
        dtype, world = torch.float32, None
        print(f"planner precision: {spec['backend']} (no learned model)")
    table = evaluate_returns(world=world, device=device, planner_dtype=dtype, **spec)
    _write_csv(table, args.out)


def _random_returns(args: argparse.Namespace) -> None:
    from hpm.data.episodes import Episodes
    from hpm.evaluation.returns import random_action_returns

    _write_csv(random_action_returns([Episodes.load(p) for p in args.data]), args.out)


def _planner_dtype(args: argparse.Namespace, device):
    """The planner's dtype from --precision on `device`, said in the job's log."""
    from hpm.precision import precision_name, resolve_precision

    dtype = resolve_precision(args.precision, device)
    print(f"planner precision: {precision_name(dtype)} (asked: {args.precision}, device: {device})")
    _say_matmul()
    return dtype


def _say_matmul() -> None:
    """Which kernel runs the float32 matmuls on the CPU (hpm.matmul), in the job's log; a bad
    HPM_MATMUL is refused here, before any work."""
    from hpm import matmul

    print(f"float32 matmul on the CPU: {matmul.describe()}")


def _model_on_heldout_data(args: argparse.Namespace):
    """The trained world model, its config, and the held-out episodes of both splits."""
    import torch

    from hpm.data.episodes import Episodes
    from hpm.world import load_world

    torch.set_num_threads(args.threads)
    _say_matmul()
    world, config = load_world(args.model, args.fingerprint)
    splits = {"heldout": [Episodes.load(p) for p in args.heldout_data],
              "test": [Episodes.load(p) for p in args.test_data]}
    return world, config, splits


def _evaluate_on_heldout_data(args: argparse.Namespace, evaluate, **options) -> None:
    """An evaluation of the model on both splits' held-out episodes, written to --out."""
    world, config, splits = _model_on_heldout_data(args)
    _write_csv(evaluate(config.env, config.method, config.seed, world, splits, history_length=config.history_length,
                        **options), args.out)


def _prediction(args: argparse.Namespace) -> None:
    from hpm.evaluation.prediction import evaluate_prediction

    _evaluate_on_heldout_data(args, evaluate_prediction, horizons=args.horizons)


def _embeddings(args: argparse.Namespace) -> None:
    from hpm.evaluation.embeddings import evaluate_embeddings

    _evaluate_on_heldout_data(args, evaluate_embeddings, stride=args.stride)


def _clustering(args: argparse.Namespace) -> None:
    import pandas as pd

    from hpm.evaluation.clustering import evaluate_clustering

    try:
        scores, coordinates = evaluate_clustering(pd.read_csv(args.embeddings), seed=args.seed)
    except ValueError as error:
        raise ValueError(f"{args.embeddings}: {error}") from error
    _write_csv(coordinates, args.pca_out)
    _write_csv(scores, args.out)  # last: the rule's first output appears only when both are written


def _report(args: argparse.Namespace) -> None:
    import pandas as pd

    from hpm.report import figures, tables
    from hpm.report.build import write_report

    write_report(
        returns=tables.load_csvs(args.returns),  # the methods' and the random actions' (artifacts.RANDOM_RETURNS)
        prediction=tables.load_csvs(args.prediction),
        scores=tables.load_csvs(args.clustering) if args.clustering else tables.no_scores(),  # no method with a z
        pca=tables.load_csvs(args.pca) if args.pca else pd.DataFrame(),
        logs=figures.read_logs(args.logs), envs=args.envs, ablations=json.loads(args.ablations),
        tables_dir=args.tables, figures_dir=args.figures)
    print(f"wrote tables to {args.tables} and figures to {args.figures}")


def _summary(args: argparse.Namespace) -> None:
    from hpm.evaluation.summary import load_results, method_times, stage_times
    from hpm.report.tables import returns_markdown, returns_table

    # the report's table: gap_closed is the share of the gap from random actions to true_dynamics
    print(returns_markdown(returns_table(load_results(args.results, args.env))).to_markdown(index=False,
                                                                                            floatfmt=".1f"))
    print()
    print(stage_times(args.results, args.env).to_markdown(index=False, floatfmt=".1f"))
    print()
    print(method_times(args.results, args.env).to_markdown(index=False, floatfmt=".1f"))


def _write_csv(table, path) -> None:
    from hpm.io import atomic_path

    with atomic_path(path) as tmp:
        table.to_csv(tmp, index=False)
    print(f"wrote {len(table)} rows to {path}")


def _model_on_heldout_data_stage(stages, name: str, help_text: str, run) -> argparse.ArgumentParser:
    """A stage that reads a trained model and the held-out data (see _model_on_heldout_data)."""
    stage = stages.add_parser(name, help=help_text)
    stage.add_argument("--model", required=True)
    stage.add_argument("--fingerprint", help="refuse a model whose training config has another fingerprint")
    stage.add_argument("--heldout-data", nargs="+", required=True, help="held-out episodes of the training settings")
    stage.add_argument("--test-data", nargs="+", required=True, help="data in test settings")
    stage.add_argument("--out", required=True)
    stage.add_argument("--threads", type=int, default=1)
    stage.set_defaults(run=run)
    return stage


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m hpm", description=__doc__)
    stages = parser.add_subparsers(dest="stage", required=True)
    collect = stages.add_parser("collect", help="random-action episodes in one setting")
    collect.add_argument("--env", required=True)
    collect.add_argument("--split", required=True, choices=tuple(SPLIT_FACTORS))
    collect.add_argument("--setting", required=True, help="setting id, e.g. mass1.5_damping1.5")
    collect.add_argument("--episodes", type=int, required=True)
    collect.add_argument("--episode-length", type=int, required=True)
    collect.add_argument("--base-seed", type=int, required=True)
    collect.add_argument("--out", required=True)
    collect.set_defaults(run=_collect)

    train = stages.add_parser("train", help="iterative model-based RL for one (env, method, seed)")
    train.add_argument("--spec", required=True, help="JSON of hpm.specs.TrainConfig")
    train.add_argument("--data", nargs="+", required=True, help="the training split's data files")
    train.add_argument("--run-dir", required=True)
    train.add_argument("--threads", type=int, default=1)
    train.add_argument("--device", required=True, help="auto, cpu or cuda (config key 'device')")
    train.add_argument("--precision", required=True, help=PRECISION_HELP)
    train.set_defaults(run=_train)

    returns = stages.add_parser("returns", help="MPC episodes in the evaluation settings")
    returns.add_argument("--spec", required=True, help="JSON of evaluate_returns' arguments")
    returns.add_argument("--model", help="trained model.pt; omit to plan in the true dynamics")
    returns.add_argument("--fingerprint", help="refuse a model whose training config has another fingerprint")
    returns.add_argument("--device", required=True, help="auto, cpu or cuda (config key 'device')")
    returns.add_argument("--precision", required=True, help=PRECISION_HELP)
    returns.add_argument("--out", required=True)
    returns.add_argument("--threads", type=int, default=1)
    returns.set_defaults(run=_returns)

    random_returns = stages.add_parser("random-returns", help="the returns of the random-action episodes of data files")
    random_returns.add_argument("--data", nargs="+", required=True, help="held-out and test data of one env")
    random_returns.add_argument("--out", required=True)
    random_returns.set_defaults(run=_random_returns)

    prediction = _model_on_heldout_data_stage(stages, "prediction", "prediction error on held-out data", _prediction)
    prediction.add_argument("--horizons", nargs="+", type=int, required=True)

    embeddings = _model_on_heldout_data_stage(stages, "embeddings", "the learned z on held-out episodes", _embeddings)
    embeddings.add_argument("--stride", type=int, required=True, help="steps between embedded steps")

    clustering = stages.add_parser("clustering", help="k-means scores (ARI, AMI, V-measure) and PCA of z")
    clustering.add_argument("--embeddings", required=True)
    clustering.add_argument("--seed", type=int, default=0, help="k-means seed")
    clustering.add_argument("--out", required=True, help="scores CSV")
    clustering.add_argument("--pca-out", required=True, help="PCA coordinates CSV")
    clustering.set_defaults(run=_clustering)

    report = stages.add_parser("report", help="the paper's tables and figures from the evaluation CSVs")
    for name, what in (("returns", "returns.csv"), ("prediction", "prediction.csv"), ("clustering", "clustering.csv"),
                       ("pca", "pca.csv"), ("logs", "training log.csv")):
        # clustering and pca: none where no method run has a z (vanilla, oracle, true_dynamics alone)
        report.add_argument(f"--{name}", nargs="*" if name in ("clustering", "pca") else "+", required=True,
                            help=f"every run's {what}")
    report.add_argument("--envs", nargs="*", default=[], help="envs that get a PCA figure (each needs embeddings)")
    report.add_argument("--ablations", default='{"top_k": {}, "similarity": {}}',
                        help="Figure 5's variants as JSON, option -> value -> method (hpm.pipeline.ablation_variants)")
    report.add_argument("--tables", required=True, help="output folder for tables")
    report.add_argument("--figures", required=True, help="output folder for figures")
    report.set_defaults(run=_report)

    summary = stages.add_parser("summary", help="test returns per method beside random actions, from every "
                                 "run under --results (the report's tables hold its config's runs alone)")
    summary.add_argument("--env", required=True)
    summary.add_argument("--results", default=artifacts.RESULTS)
    summary.set_defaults(run=_summary)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if "SLURM_JOB_ID" in os.environ:  # provenance in the job's log: which Slurm job and step ran it
        print(f"hpm {args.stage}: Slurm job {os.environ['SLURM_JOB_ID']}, step {os.environ.get('SLURM_STEP_ID', '-')}, "
              f"node {os.environ.get('SLURMD_NODENAME', '-')}", file=sys.stderr)
    try:
        args.run(args)
    except (ValueError, KeyError, RuntimeError, FileNotFoundError) as error:
        print(f"hpm {args.stage}: error: {error}", file=sys.stderr)
        return 2
    return 0
