"""Why an agent does or does not learn a task: one training run in the paper's loop shape (a few
random episodes, then MPC episodes every iteration), measured at every iteration on the states
the MPC episodes visit.

    python benchmarks/learning_diagnostics.py --env halfcheetah --method vanilla --seed 0 \
        --iterations 10 --episodes-per-iteration 10 --epochs 50 [--random-episodes 1] \
        [--hidden 128 --layers 3] [--horizon 15 --population 60 --elites 12 --cem-iterations 3 \
        --particles 5] [--reference [--reference-data]] [--out diagnostics.csv]

Per iteration (before the model is refitted on that iteration's episodes, i.e. on states it has
not been trained on) it prints:
  return      mean return of the iteration's MPC episodes (the training return of log.csv)
  err1/err10  the model's 1- and 10-step open-loop error (MSE in units of the held-out random-action
              observations' std, as the prediction stage's)
              on those MPC episodes, and beside them on held-out random-action episodes
  planned     the return over the planner's horizon H that the model promised for the plan it
              chose at each step (mean prediction), averaged over the steps with H steps left
  executed    the model's return for the H actions actually executed from that step
  realised    the rewards actually collected over those H steps
planned - realised is what the planner gains from the model's errors (model exploitation,
with replanning); executed - realised is the model's own H-step reward error on visited states.
Then the fit: gradient steps so far and the last epoch's loss.

--reference also plans in the true dynamics (the same planner, one episode per training
setting) and prints that return with the random-action return: the two ends of the gap a learned
agent closes (hpm.report.tables). With --reference-data those true-dynamics episodes join the
initial data: whether a model that has seen the task solved from the start then plans with it
tells a lack of such data (exploration) from a model that cannot represent the task. Then each
iteration also prints, on those episodes (before that iteration's fit, so they have been in its
data since iteration 0): ref1/ref10, the 1- and 10-step errors, and ref_executed/ref_realised,
the model's H-step return for their own actions against the rewards they got, and ref_planned,
the model's return for what the agent's planner chooses in the model at those same states.
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np
import pandas as pd
import torch

from hpm import envs, pipeline
from hpm.config import DEFAULT_CONFIG, load_config
from hpm.data.transitions import TransitionSet
from hpm.evaluation.prediction import observation_scale, prediction_errors
from hpm.interaction import collect_random_episodes, make_envs, run_episodes
from hpm.planning.mpc import MPC, ModelObjectiveFactory, true_objective_factory
from hpm.planning.rollouts import ModelRollout
from hpm.seeding import derive_seed
from hpm.training import loop

# With --reference-data: the model's errors and H-step returns on the true-dynamics episodes.
REFERENCE_COLUMNS = (("ref1", 7, 3), ("ref10", 7, 3), ("ref_planned", 11, 1), ("ref_executed", 12, 1),
                     ("ref_realised", 12, 1))


class RecordingPolicy:
    """An MPC policy that also records, per step, the observation, the context and the model's
    predicted H-step return of the plan it chose."""

    def __init__(self, mpc: MPC, world, rollout: ModelRollout):
        self.mpc, self.world, self.rollout = mpc, world, rollout
        self.obs, self.context, self.planned = [], [], []

    def reset(self, seeds):
        self.mpc.reset(seeds)

    def act(self, obs, histories, log_factors):
        actions = self.mpc.act(obs, histories, log_factors)
        z = self.world.online_context(obs, histories, log_factors)
        self.obs.append(obs)
        self.context.append(z)
        self.planned.append(self.rollout.returns(obs, self.mpc.plan[:, None], z)[:, 0])
        return actions


def exploitation(policy: RecordingPolicy, episodes, horizon: int) -> dict[str, float]:
    """Mean planned, executed-in-the-model and realised H-step returns over every step with H steps left."""
    steps = len(episodes[0].rewards) - horizon + 1
    obs = torch.stack(policy.obs[:steps], 1)  # (N, T', D)
    context = torch.stack(policy.context[:steps], 1)
    planned = torch.stack(policy.planned[:steps], 1)
    actions = torch.as_tensor(np.stack([e.actions for e in episodes]), dtype=torch.float32)
    executed_plans = torch.stack([actions[:, t:t + horizon] for t in range(steps)], 1)  # (N, T', H, A)
    executed = policy.rollout.returns(obs.flatten(0, 1), executed_plans.flatten(0, 1)[:, None],
                                      context.flatten(0, 1))[:, 0]
    rewards = np.stack([e.rewards for e in episodes])
    realised = np.stack([rewards[:, t:t + horizon].sum(1) for t in range(steps)], 1)
    return {"planned": float(planned.mean()), "executed": float(executed.mean()), "realised": float(realised.mean())}


@torch.no_grad()
def replayed_exploitation(policy: RecordingPolicy, episodes, horizon: int, history_length: int,
                          seeds: list[int]) -> dict[str, float]:
    """exploitation() on recorded episodes another policy produced (the true-dynamics planner's):
    `policy` plans at their states, replayed in order so that its warm start is as in an episode,
    but their own actions are what `executed` and `realised` score. ref_planned well under
    ref_executed: the planner does not find in the model what the model itself rates higher."""
    parts = [TransitionSet.from_episodes([e], history_length) for e in episodes]
    obs, histories, log_factors = (torch.stack([getattr(ts, k) for ts in parts]) for k in
                                   ("observations", "histories", "log_factors"))  # (N, T, ...)
    policy.reset(seeds)
    for t in range(len(episodes[0].rewards) - horizon + 1):
        policy.act(obs[:, t], histories[:, t], log_factors[:, t])
    return {f"ref_{k}": v for k, v in exploitation(policy, episodes, horizon).items()}


def state_errors(world, files, history_length: int, scale) -> tuple[float, float]:
    rows = pd.DataFrame(prediction_errors(world, files, [1, 10], history_length, scale))
    by_horizon = rows.groupby("horizon")["mse_normalized"].mean()
    return float(by_horizon[1]), float(by_horizon[10])


def add_planner_arguments(parser: argparse.ArgumentParser) -> None:
    """CEM's sizes (defaults: the quick preset's), as planner_of reads them."""
    for name, default in (("horizon", 15), ("population", 60), ("elites", 12), ("cem-iterations", 3)):
        parser.add_argument(f"--{name}", type=int, default=default)


def add_model_and_planner_arguments(parser: argparse.ArgumentParser) -> None:
    """The model's and the planner's sizes (defaults: the quick preset's) and the threads."""
    for name, default in (("hidden", 128), ("layers", 3)):
        parser.add_argument(f"--{name}", type=int, default=default)
    add_planner_arguments(parser)
    for name, default in (("particles", 5), ("threads", 1)):
        parser.add_argument(f"--{name}", type=int, default=default)


def planner_of(args, paper):
    """The CEM config of the arguments, the rest (alpha, initial variance) the paper's."""
    return pipeline.planner_config(paper, horizon=args.horizon, population=args.population, elites=args.elites,
                                   iterations=args.cem_iterations)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", default="halfcheetah")
    parser.add_argument("--method", default="vanilla", help="an entry of config.yaml's method table")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--episode-length", type=int, default=200)
    parser.add_argument("--random-episodes", type=int, default=1, help="per training setting, before iteration 0")
    parser.add_argument("--iterations", type=int, default=10)
    parser.add_argument("--episodes-per-iteration", type=int, default=10)
    parser.add_argument("--epochs", type=int, default=50, help="per iteration")
    add_model_and_planner_arguments(parser)
    parser.add_argument("--reference", action="store_true", help="also plan in the true dynamics")
    parser.add_argument("--reference-data", action="store_true",
                        help="with --reference: add its true-dynamics episodes to the initial data")
    parser.add_argument("--out", help="CSV of the per-iteration figures")
    args = parser.parse_args()
    if args.reference_data and not args.reference:
        parser.error("--reference-data needs --reference (its episodes are the data it adds)")
    torch.set_num_threads(args.threads)
    paper = load_config(DEFAULT_CONFIG)
    planner = planner_of(args, paper)
    config = pipeline.train_config(
        paper, args.env, args.method, args.seed, episode_length=args.episode_length, iterations=args.iterations,
        epochs=args.epochs, episodes_per_iteration=args.episodes_per_iteration, planner=planner,
        particles=args.particles, dynamics=pipeline.dynamics_config(paper, hidden=args.hidden, layers=args.layers))
    settings = config.train_settings
    initial = [collect_random_episodes(args.env, "train", s, args.random_episodes, args.episode_length, 0)
               for s in settings]
    heldout = [collect_random_episodes(args.env, "heldout", s, 1, args.episode_length, 0) for s in settings]
    scale = observation_scale(heldout)  # one scale for every iteration, as the prediction stage's
    print(f"{args.env} {args.method} seed {args.seed}: {args.random_episodes} random episode(s) per training setting, "
          f"{args.iterations} iterations x {args.episodes_per_iteration} MPC episodes of {args.episode_length} steps, "
          f"{args.epochs} epochs per iteration; model {args.layers} x {args.hidden}; "
          f"CEM {dataclasses.asdict(planner)}, "
          f"{args.particles} particles; {args.threads} thread(s)")
    if args.reference:
        started = time.perf_counter()
        seeds = [derive_seed(0, "diagnostics-reference", i) for i in range(len(settings))]
        mpc = MPC(true_objective_factory(args.env, settings), planner, initial[0].actions.shape[1])
        reference = run_episodes(make_envs(args.env, settings, args.episode_length), mpc, seeds, config.history_length)
        true_returns = [e.rewards.sum() for e in reference]
        if args.reference_data:  # the model then sees what the task's solution looks like from the start
            initial += reference
        random_returns = [e.rewards.sum() for e in heldout]
        print(f"reference: true dynamics {np.mean(true_returns):.1f} (per setting {np.round(true_returns, 1)}), "
              f"random actions {np.mean(random_returns):.1f}; {time.perf_counter() - started:.0f} s")
    act_dim = initial[0].actions.shape[1]
    trajectories = (len(settings) * (args.random_episodes + args.reference_data)
                    + (args.iterations - 1) * args.episodes_per_iteration)
    world = loop.build_world(config, initial[0].observations.shape[1], act_dim, trajectories)
    optimizer = loop.make_optimizer(world, config)
    rollout = ModelRollout(world.dynamics, envs.env_class(args.env).reward, args.particles)
    collected, rows, gradient_steps = [], [], 0
    header = (f"{'it':>3} {'trans':>6} {'steps':>7} {'return':>8} {'err1':>7} {'err10':>8} {'rand1':>7} {'rand10':>8} "
              f"{'planned':>8} {'executed':>8} {'realised':>8} {'loss':>8} {'s':>5}")
    if args.reference_data:
        header += "".join(f" {k:>{w}}" for k, w, _ in REFERENCE_COLUMNS)
    print(header)
    for iteration in range(args.iterations):
        started = time.perf_counter()
        row = {"iteration": iteration}
        if iteration > 0:
            rng = np.random.default_rng(derive_seed(0, "diagnostics", args.env, args.seed, iteration))
            chosen = [settings[i] for i in rng.integers(len(settings), size=args.episodes_per_iteration)]
            seeds = [int(s) for s in rng.integers(2**31, size=len(chosen))]
            policy = RecordingPolicy(MPC(ModelObjectiveFactory(world, args.env, args.particles), planner, act_dim),
                                     world, rollout)
            new = run_episodes(make_envs(args.env, chosen, args.episode_length), policy, seeds, config.history_length)
            row["return"] = float(np.mean([e.rewards.sum() for e in new]))
            row["err1"], row["err10"] = state_errors(world, new, config.history_length, scale)
            row["rand1"], row["rand10"] = state_errors(world, heldout, config.history_length, scale)
            row.update(exploitation(policy, new, args.horizon))
            if args.reference_data:  # in the data since iteration 0: how well the model has learnt them
                row["ref1"], row["ref10"] = state_errors(world, reference, config.history_length, scale)
                replay = RecordingPolicy(MPC(ModelObjectiveFactory(world, args.env, args.particles), planner,
                                             act_dim), world, rollout)
                row.update(replayed_exploitation(replay, reference, args.horizon, config.history_length,
                                                 [derive_seed(0, "diagnostics-replay", iteration, i)
                                                  for i in range(len(reference))]))
            collected.extend(new)
        data = TransitionSet.from_episodes(initial + collected, config.history_length)
        fit_rng = np.random.default_rng(derive_seed(0, "diagnostics-fit", args.env, args.seed, iteration))
        losses = loop.fit(world, optimizer, data, config, fit_rng, iteration)
        gradient_steps += loop.SegmentSampler(data, config, world.dynamics.ensemble_size).steps_per_epoch * args.epochs
        row.update({"transitions": len(data), "gradient_steps": gradient_steps, "loss": losses["loss_total"],
                    "seconds": time.perf_counter() - started})
        rows.append(row)
        shown = {k: row.get(k, np.nan) for k in ("return", "err1", "err10", "rand1", "rand10", "planned", "executed",
                                                 "realised")}
        line = (f"{iteration:>3} {len(data):>6} {gradient_steps:>7} {shown['return']:>8.1f} {shown['err1']:>7.3f} "
                f"{shown['err10']:>8.3f} {shown['rand1']:>7.3f} {shown['rand10']:>8.3f} {shown['planned']:>8.1f} "
                f"{shown['executed']:>8.1f} {shown['realised']:>8.1f} {row['loss']:>8.3f} {row['seconds']:>5.0f}")
        if args.reference_data:
            line += "".join(f" {row.get(k, np.nan):>{w}.{d}f}" for k, w, d in REFERENCE_COLUMNS)
        print(line, flush=True)
    if args.out:
        pd.DataFrame(rows).to_csv(args.out, index=False)


if __name__ == "__main__":
    main()
