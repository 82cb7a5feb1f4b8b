"""How well a method's z clusters after fitting on the collect stage's random-action data
alone (no MPC iterations): a fast probe of context-learning settings.

    python benchmarks/clustering_probe.py --env pendulum --kind hpm --epochs 100 \
        --option relation_weight=10 [--results results] [--seed 0]

Reads results/data/{env}/{train,heldout,test}/*.npz (run the collect stage first), fits the
world model as iteration 0 of the train stage does (the quick preset's model unless told
otherwise), and prints the clustering stage's scores of z (k-means per step and per episode,
logistic-regression accuracy, R^2 of the log factors) for the heldout (training settings) and
test splits, with the fit's wall time.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
import torch

from hpm import artifacts, pipeline
from hpm.config import DEFAULT_CONFIG, load_config
from hpm.data.episodes import Episodes
from hpm.data.transitions import TransitionSet
from hpm.evaluation.clustering import SCORE_COLUMNS, evaluate_clustering
from hpm.evaluation.embeddings import evaluate_embeddings
from hpm.training import loop


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", default="pendulum")
    parser.add_argument("--kind", default="hpm")
    parser.add_argument("--option", action="append", default=[], help="method option key=JSON value")
    parser.add_argument("--epochs", type=int, default=100)
    parser.add_argument("--hidden", type=int, default=128)
    parser.add_argument("--layers", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--results", default=artifacts.RESULTS)
    parser.add_argument("--threads", type=int, default=1)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    options = {key: json.loads(value) for key, value in (o.split("=", 1) for o in args.option)}
    results = Path(args.results)
    split_files = {split: [Episodes.load(p) for p in
                           sorted(results.glob(artifacts.pattern(artifacts.DATA, env=args.env, split=split)))]
                   for split in ("train", "heldout", "test")}
    if not all(split_files.values()):
        raise SystemExit(f"no collected {args.env} data under {results}: run the collect stage first")
    train_files = split_files["train"]
    paper = load_config(DEFAULT_CONFIG)  # the rest as in the paper's protocol
    config = pipeline.train_config(paper, args.env, "vanilla", args.seed, method=args.kind, method_kind=args.kind,
                                   base_seed=0, episode_length=len(train_files[0].rewards), train_settings=[],
                                   method_options=options, epochs=args.epochs,
                                   dynamics=pipeline.dynamics_config(paper, hidden=args.hidden, layers=args.layers))
    data = TransitionSet.from_episodes(train_files, config.history_length)
    world = loop.build_world(config, data.observations.shape[1], data.actions.shape[1], data.num_trajectories)
    optimizer = loop.make_optimizer(world, config)
    started = time.perf_counter()
    losses = loop.fit(world, optimizer, data, config, np.random.default_rng(args.seed))
    seconds = time.perf_counter() - started
    embeddings = evaluate_embeddings(args.env, args.kind, args.seed, world.eval(),
                                     {"heldout": split_files["heldout"], "test": split_files["test"]},
                                     config.history_length, stride=5)
    scores, _ = evaluate_clustering(embeddings)
    print(f"{args.env} {args.kind} {options} epochs={args.epochs}: fit {seconds:.1f} s, "
          f"prediction loss {losses['loss_prediction']:.3f}")
    print(scores[["split", "settings", "episodes", "points", *SCORE_COLUMNS]]
          .to_string(index=False, float_format="%.3f"))


if __name__ == "__main__":
    main()
