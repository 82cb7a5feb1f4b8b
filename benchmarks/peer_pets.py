r"""This project's vanilla agent beside mbrl-lib's own PETS (`mbrl.algorithms.pets.train`), on the
same env and setting, with the same model, planner, data schedule and epochs: a check that the
core learns as fast as the library a user would pick instead.

    python benchmarks/peer_pets.py --env pendulum halfcheetah --seeds 0 1 2 [--iterations 9] \
        [--episodes-per-iteration 5] [--random-episodes 1] [--epochs 50] [--episode-length 200] \
        [--hidden 128 --layers 3] [--horizon 15 --population 60 --elites 12 --cem-iterations 3 \
        --particles 5] [--systems ours mbrl-lib] [--same-initial-states] [--out peer_pets.csv] [--keep DIR]

Both: `--random-episodes` random-action episodes in the env at factor 1.0, then `--iterations`
rounds of (fit the model on all data for `--epochs` epochs at batch 256 per member, then plan
`--episodes-per-iteration` MPC episodes with it). Models: a probabilistic ensemble of 5 MLPs
(SiLU, learned soft log-variance bounds), trained on normalised inputs towards normalised
state deltas, one bootstrap per member; particles each fixed to one member; CEM with the same
population, elites, iterations, horizon and momentum, truncated samples within the action bounds.
mbrl-lib's planner reward is ours (its reward function sees only the action and the next state:
for pendulum, whose cost is on the state before the step, it is charged on the next state, the
same sum over a horizon shifted by one step). Returns are the env's own.

Prints, per env, system and seed, the mean return of each iteration's MPC episodes (the learning
curve), then per env and system the final iteration's mean over seeds with a 95% bootstrap
interval (hpm.report.stats). mbrl-lib runs in a throwaway venv (benchmarks/peer_mbrl.py's
docstring has the recipe; `--systems ours` runs this project's side alone, anywhere).
"""

from __future__ import annotations

import argparse
import contextlib
import tempfile
import time
from pathlib import Path

import gymnasium
import pandas as pd
import torch
from learning_diagnostics import add_model_and_planner_arguments, planner_of  # beside this script

from hpm import envs, pipeline
from hpm.config import DEFAULT_CONFIG, load_config
from hpm.interaction import collect_random_episodes
from hpm.report.stats import mean_and_ci
from hpm.training import loop

BATCH = 256  # transitions per member and step, as config.yaml's training.batch_size


def our_config(env: str, seed: int, args):
    """The training run of this project's side: vanilla in the unit setting."""
    paper = load_config(DEFAULT_CONFIG)
    return pipeline.train_config(
        paper, env, "vanilla", seed, episode_length=args.episode_length, train_settings=[envs.unit_setting(env)],
        iterations=args.iterations + 1, epochs=args.epochs, episodes_per_iteration=args.episodes_per_iteration,
        batch_size=BATCH, planner=planner_of(args, paper), particles=args.particles,
        dynamics=pipeline.dynamics_config(paper, hidden=args.hidden, layers=args.layers))


def episode_seeds(env: str, seed: int, args) -> list[int]:
    """The reset seeds of our run's MPC episodes, round by round (hpm.training.loop.mpc_episodes)."""
    config = our_config(env, seed, args)
    return [s for iteration in range(1, config.iterations) for s in loop.mpc_episodes(config, iteration)[1]]


class ReplayedResets(gymnasium.Wrapper):
    """Each unseeded reset takes the next of `seeds`: mbrl-lib's loop resets its env without a
    seed, and this gives its episodes, round by round, the initial states of ours."""

    def __init__(self, env, seeds):
        super().__init__(env)
        self.seeds = list(seeds)

    def reset(self, *, seed=None, options=None):
        if seed is None and self.seeds:
            seed = self.seeds.pop(0)
        return self.env.reset(seed=seed, options=options)


def ours(env: str, seed: int, args) -> list[float]:
    """This project's vanilla in the unit setting: hpm.training.loop.train, as the train stage runs it."""
    config = our_config(env, seed, args)
    initial = [collect_random_episodes(env, "train", envs.unit_setting(env), args.random_episodes, args.episode_length,
                                       seed)]
    with run_directory(args, env, "ours", seed) as run_dir:
        loop.train(config, initial, run_dir, threads=args.threads)
        log = pd.read_csv(Path(run_dir) / "log.csv")
    return log["train_return"].dropna().tolist()


def kept_directory(args, env: str, system: str, seed: int) -> Path:
    """`--keep`/<env>/<system>/seed<seed>: one folder per run, so no run resumes or overwrites another's."""
    return Path(args.keep) / env / system / f"seed{seed}"


@contextlib.contextmanager
def run_directory(args, env: str, system: str, seed: int):
    """Where a run writes its model and logs: `--keep`/<env>/<system>/seed<seed>, kept, or a temporary one."""
    if args.keep is None:
        with tempfile.TemporaryDirectory() as run_dir:
            yield run_dir
        return
    run_dir = kept_directory(args, env, system, seed)
    run_dir.mkdir(parents=True, exist_ok=True)
    yield str(run_dir)


def mbrl_cem_config(args) -> dict:
    """mbrl-lib's CEMOptimizer at the arguments' sizes, with the paper's momentum: our CEM's settings."""
    return {"_target_": "mbrl.planning.CEMOptimizer", "num_iterations": args.cem_iterations,
            "elite_ratio": args.elites / args.population, "population_size": args.population,
            "alpha": pipeline.planner_config(load_config(DEFAULT_CONFIG)).alpha,
            "lower_bound": "???", "upper_bound": "???", "return_mean_elites": True,
            "device": "cpu", "clipped_normal": False}


def mbrl_model_config(args, in_size: int | str = "???", out_size: int | str = "???") -> dict:
    """mbrl-lib's GaussianMLP at the arguments' sizes: our model's (ensemble of 5, SiLU, learned
    log-variance bounds); PETS fills in the sizes itself, a loader of a kept model gives them."""
    return {"_target_": "mbrl.models.GaussianMLP", "_recursive_": False, "device": "cpu", "num_layers": args.layers,
            "in_size": in_size, "out_size": out_size, "ensemble_size": 5, "hid_size": args.hidden,
            "deterministic": False, "propagation_method": "fixed_model", "learn_logvar_bounds": True,
            "activation_fn_cfg": {"_target_": "torch.nn.SiLU"}}


def theirs(env_name: str, seed: int, args) -> list[float]:
    """mbrl-lib's PETS at the same sizes and schedule."""
    import mbrl.algorithms.pets
    import omegaconf

    env = envs.make(env_name, envs.unit_setting(env_name), episode_length=args.episode_length)
    env.reset(seed=seed)
    env.action_space.seed(seed)
    if args.same_initial_states:  # the random episode from the run's seed, then our rounds' states
        env = ReplayedResets(env, [seed] + episode_seeds(env_name, seed, args))
    act_dim = env.action_space.shape[0]
    reward = envs.env_class(env_name).planning_reward
    batch = args.episode_length * args.episodes_per_iteration
    initial_steps, mpc_steps = args.random_episodes * args.episode_length, args.iterations * batch
    cfg = omegaconf.OmegaConf.create({
        "seed": seed, "device": "cpu", "debug_mode": False,
        "algorithm": {
            "name": "pets", "normalize": True, "normalize_double_precision": True, "target_is_delta": True,
            "initial_exploration_steps": initial_steps, "freq_train_model": batch,
            # mbrl-lib's replay buffer holds `num_steps` by default, the random steps not counted: it
            # would overwrite the oldest data in the last rounds, where ours keeps all of it.
            "dataset_size": initial_steps + mpc_steps,
            "learned_rewards": False, "num_particles": args.particles,
            "agent": {
                "_target_": "mbrl.planning.TrajectoryOptimizerAgent", "_recursive_": False,
                "action_lb": [-1.0] * act_dim, "action_ub": [1.0] * act_dim, "planning_horizon": args.horizon,
                "replan_freq": 1, "verbose": False,
                "optimizer_cfg": mbrl_cem_config(args),
            },
        },
        "dynamics_model": mbrl_model_config(args),
        "overrides": {
            "trial_length": args.episode_length, "num_steps": mpc_steps, "model_lr": 1e-3,
            "model_wd": 0.0, "model_batch_size": BATCH, "validation_ratio": 0.0, "freq_train_model": batch,
            "num_epochs_train_model": args.epochs, "patience": args.epochs, "planning_horizon": args.horizon,
            "learned_rewards": False,
        },
    })

    def reward_fn(action, next_obs):  # mbrl-lib's signature: the next state only, which is all ours reads
        return reward(next_obs, action, next_obs)[:, None]

    def no_termination(action, next_obs):
        return torch.zeros(len(next_obs), 1, dtype=torch.bool)

    torch.manual_seed(seed)
    with run_directory(args, env_name, "mbrl-lib", seed) as work_dir:  # kept: its last fit's model and data
        mbrl.algorithms.pets.train(env, no_termination, reward_fn, cfg, silent=False, work_dir=work_dir)
        episodes = pd.read_csv(Path(work_dir) / "results.csv")["episode_reward"].to_numpy()
    return [float(x) for x in episodes.reshape(args.iterations, args.episodes_per_iteration).mean(1)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", nargs="+", default=["pendulum", "halfcheetah"])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--systems", nargs="+", default=["ours", "mbrl-lib"], choices=["ours", "mbrl-lib"])
    parser.add_argument("--episode-length", type=int, default=200)
    parser.add_argument("--same-initial-states", action="store_true",
                        help="mbrl-lib's episodes start where ours do (same reset seeds, round by round)")
    parser.add_argument("--random-episodes", type=int, default=1)
    parser.add_argument("--iterations", type=int, default=9, help="rounds of fit + MPC episodes")
    parser.add_argument("--episodes-per-iteration", type=int, default=5)
    parser.add_argument("--epochs", type=int, default=50, help="per fit")
    add_model_and_planner_arguments(parser)
    parser.add_argument("--out", help="CSV of every learning curve")
    parser.add_argument("--keep", help="keep each run's directory (models, logs) under this folder")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    if args.keep is not None:  # refused before any run, not after the first ones
        for kept in (kept_directory(args, env, system, seed) for env in args.env for system in args.systems
                     for seed in args.seeds):
            if kept.exists() and any(kept.iterdir()):
                parser.error(f"--keep: {kept} is not empty; a kept run is not overwritten")
    run = {"ours": ours, "mbrl-lib": theirs}
    print(f"{args.random_episodes} random episode(s), then {args.iterations} x (fit {args.epochs} epochs, "
          f"{args.episodes_per_iteration} MPC episodes of {args.episode_length} steps); model {args.layers} x "
          f"{args.hidden}, ensemble 5; CEM population {args.population}, {args.elites} elites, {args.cem_iterations} "
          f"iterations, horizon {args.horizon}, {args.particles} particles; {args.threads} thread(s)", flush=True)
    rows = []
    for env in args.env:
        for system in args.systems:
            for seed in args.seeds:
                started = time.perf_counter()
                curve = run[system](env, seed, args)
                seconds = time.perf_counter() - started
                rows += [{"env": env, "system": system, "seed": seed, "iteration": i + 1, "return": r,
                          "seconds": seconds} for i, r in enumerate(curve)]
                print(f"{env} {system} seed {seed} ({seconds:.0f} s): " + " ".join(f"{r:.1f}" for r in curve),
                      flush=True)
    table = pd.DataFrame(rows)
    if args.out:
        table.to_csv(args.out, index=False)
    final = table[table["iteration"] == args.iterations]
    print("final iteration's mean return over seeds [95% interval]:")
    for (env, system), part in final.groupby(["env", "system"], sort=False):
        stats = mean_and_ci(part["return"].to_numpy())
        print(f"  {env} {system}: {stats['mean']:.1f} [{stats['ci_low']:.1f}, {stats['ci_high']:.1f}] "
              f"over {stats['n']} seeds")


if __name__ == "__main__":
    main()
