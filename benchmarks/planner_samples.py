"""Return against samples: CEM and iCEM planning the same episodes, in the true dynamics or in a
trained model, with the model rows (candidate sequences x particles) each spends per env step.

    python benchmarks/planner_samples.py --env pendulum halfcheetah --seeds 0 1 2 \
        [--episode-length 200] [--settings 1.0 1.5] [--horizon 30] [--model results/runs/.../model.pt] \
        [--cem 200:50:5] [--icem 50:10:5 25:5:5] [--threads 1] [--precision float32 bfloat16]

A planner is population:elites:iterations at the paper's alpha and initial variance
(config.yaml); iCEM with config.yaml's noise_beta, population_decay, keep_elites, bounds and
execute, or with the noise exponent of a fourth field (`--icem 90:18:3:0.5`), the bounds'
handling of a fifth and what is executed of a sixth (`--icem 120:24:2:0:clip:mean`;
planner.bounds, planner.execute). With
--model, planning is in that trained model (its env, 20 particles unless --particles) and the
true dynamics are not used; without, in each setting's true dynamics (rows = candidate
sequences). Per (env, planner): the mean return over settings and seeds with a 95% bootstrap
interval over seeds (hpm.report.stats), the rows per env step, and that as a fraction of the
paper's CEM's (config.yaml's planner); below each row, its per-seed returns, which runs over
other seeds pool with.

With --model and `--precision float32 bfloat16` every planner plans the same episodes (the same
seeds) with the model's MLP in each number format (planner.precision; bfloat16 refused where
the CPU lacks it, hpm.precision), and a row per planner gives the paired difference, bfloat16
minus float32, of the per-seed mean returns with its 95% bootstrap interval over seeds, and
the ratio of their wall times: whether bfloat16 planning changes what a trained model's
planner achieves, and what it saves.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

from hpm import envs, pipeline, precision
from hpm.config import DEFAULT_CONFIG, load_config
from hpm.interaction import make_envs, run_episodes
from hpm.planning.icem import samples_per_step
from hpm.planning.mpc import MPC, ModelObjectiveFactory, true_objective_factory
from hpm.report.stats import mean_and_ci
from hpm.seeding import derive_seed
from hpm.world import load_world


def planner_of(text: str, kind: str, horizon: int, paper):
    """population:elites:iterations, and for iCEM optionally :noise_beta, :bounds and :execute
    (else config.yaml's)."""
    fields = text.split(":")
    if len(fields) not in ((3, 4, 5, 6) if kind == "icem" else (3,)):
        raise SystemExit(f"{kind} planner {text!r}: expected population:elites:iterations"
                         + ("[:noise_beta[:bounds[:execute]]]" if kind == "icem" else ""))
    population, elites, iterations = (int(x) for x in fields[:3])
    options = {"noise_beta": float(fields[3])} if len(fields) > 3 else {}
    if len(fields) > 4:
        options["bounds"] = fields[4]
    if len(fields) > 5:
        options["execute"] = fields[5]
    try:
        return pipeline.planner_config(paper, kind=kind, horizon=horizon, population=population, elites=elites,
                                       iterations=iterations, **options)
    except ValueError as error:
        raise SystemExit(f"{kind} planner {text!r}: {error}") from None


def rows_per_step(config, particles: int) -> int:
    """Model rows one env step evaluates: every candidate of every iteration, times the particles."""
    if config.kind == "cem":
        return config.population * config.iterations * particles
    return samples_per_step(config) * particles


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", nargs="+", default=["pendulum", "halfcheetah"])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--settings", type=float, nargs="+", default=[1.0, 1.5],
                        help="scale factors, every parameter of the env scaled alike")
    parser.add_argument("--episode-length", type=int, default=200)
    parser.add_argument("--horizon", type=int, default=30)
    parser.add_argument("--cem", nargs="*", default=["200:50:5"], help="population:elites:iterations")
    parser.add_argument("--icem", nargs="*", default=["50:10:5", "25:5:5"],
                        help="population:elites:iterations[:noise_beta[:bounds[:execute]]]")
    parser.add_argument("--model", help="plan in this trained model (its env only) instead of the true dynamics")
    parser.add_argument("--particles", type=int, default=20)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--precision", nargs="+", choices=["float32", "bfloat16"], default=["float32"],
                        help="the model's number format in planning (with --model; several: paired rows)")
    args = parser.parse_args()
    if not args.model and args.precision != ["float32"]:
        raise SystemExit("--precision applies to planning in a trained model: give --model")
    dtypes = {name: precision.resolve_precision(name, "cpu") for name in args.precision}
    torch.set_num_threads(args.threads)
    paper = load_config(DEFAULT_CONFIG)
    planners = ([("cem " + p, planner_of(p, "cem", args.horizon, paper)) for p in args.cem]
                + [("icem " + p, planner_of(p, "icem", args.horizon, paper)) for p in args.icem])
    world = config = None
    if args.model:
        world, config = load_world(args.model)
        args.env = [config.env]
    particles = args.particles if world is not None else 1
    print(f"{'model ' + args.model if world is not None else 'true dynamics'}; settings x{args.settings}, "
          f"{args.episode_length}-step episodes, horizon {args.horizon}, seeds {args.seeds}; {args.threads} thread(s)")
    print(f"{'env':>12} {'planner':>28} {'rows/step':>10} {'of cem':>7} {'return':>9} {'95% interval':>20} {'s':>6}")
    reference_rows = rows_per_step(pipeline.planner_config(paper, kind="cem"), particles)  # the paper's
    for env in args.env:
        settings = [{name: factor for name in envs.env_class(env).parameters} for factor in args.settings]
        batch = make_envs(env, settings, args.episode_length)
        act_dim = batch[0].action_space.shape[0]
        for label, cem in planners:
            rows = rows_per_step(cem, particles)
            per_seed, seconds = {}, {}
            for name, dtype in dtypes.items():
                started, per_seed[name] = time.perf_counter(), []
                for seed in args.seeds:
                    if world is not None:
                        factory = ModelObjectiveFactory(world, env, particles, dtype=dtype)
                    else:
                        factory = true_objective_factory(env, settings)
                    episode_seeds = [derive_seed(seed, "planner-samples", env, i) for i in range(len(settings))]
                    episodes = run_episodes(batch, MPC(factory, cem, act_dim), episode_seeds,
                                            paper["model"]["history_length"])
                    per_seed[name].append(np.mean([e.rewards.sum() for e in episodes]))
                seconds[name] = time.perf_counter() - started
                stats = mean_and_ci(np.array(per_seed[name]))
                row_label = label if len(dtypes) == 1 else f"{label} {name}"
                print(f"{env:>12} {row_label:>28} {rows:>10} {rows / reference_rows:>7.0%} {stats['mean']:>9.1f} "
                      f"[{stats['ci_low']:>8.1f}, {stats['ci_high']:>8.1f}] {seconds[name]:>6.0f}", flush=True)
                # so that runs over other seeds can be pooled (hpm.report.stats.mean_and_ci of the lot)
                print(f"{'':>12} {'per seed':>28} " + " ".join(f"{v:.2f}" for v in per_seed[name]), flush=True)
            if len(dtypes) > 1:  # paired: the same episodes in both formats
                first, *others = dtypes
                for name in others:
                    paired = mean_and_ci(np.array(per_seed[name]) - np.array(per_seed[first]))
                    print(f"{env:>12} {label + ' ' + name + ' - ' + first:>28} {'':>10} {'':>7} "
                          f"{paired['mean']:>9.1f} [{paired['ci_low']:>8.1f}, {paired['ci_high']:>8.1f}] "
                          f"x{seconds[first] / seconds[name]:>5.2f}", flush=True)


if __name__ == "__main__":
    main()
