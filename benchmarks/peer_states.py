r"""How hard the peer check's initial states are for the planner itself: each round's MPC episodes
of `benchmarks/peer_pets.py` (this project's reset seeds, which `--same-initial-states` gives
mbrl-lib too), planned in the true dynamics with this project's CEM at the peer's sizes (the
same planner as mbrl-lib's CEMOptimizer there: docs/learning.md) from several planner seeds, or
(`--rollout-noise`) in the true dynamics with Gaussian noise on every predicted step, averaged
over particles as a probabilistic model's rollouts are. `--planner mbrl-lib` plans in the true
dynamics with mbrl-lib's own TrajectoryOptimizerAgent and CEMOptimizer at the same settings
instead (run it in the throwaway venv of benchmarks/peer_mbrl.py): whether a state is hard for
CEM at these settings or for this project's implementation of it.

    python benchmarks/peer_states.py --env pendulum --seeds 0 1 2 --rounds 8 9 [--planner-seeds 8] \
        [--failure-below -1000] [--rollout-noise 0.01 0.01 0.1 | --planner mbrl-lib] \
        [the model and planner sizes of peer_pets.py]

Prints, per seed and round, each episode's initial state, its mean return over the planner seeds
and how many of them end below `--failure-below` (for pendulum, about -1500 is a pendulum never
swung up). A learned agent's round mean can then be read against what the true dynamics make of
the same states with the same planner (docs/learning.md, "The peer check").
"""

from __future__ import annotations

import argparse

import numpy as np
import torch
from learning_diagnostics import add_model_and_planner_arguments, planner_of  # beside this script
from peer_pets import mbrl_cem_config, our_config

from hpm import envs
from hpm.config import DEFAULT_CONFIG, load_config
from hpm.interaction import make_envs, run_episodes
from hpm.planning.mpc import MPC, true_objective_factory
from hpm.planning.rollouts import TrueRollout
from hpm.seeding import derive_seed
from hpm.training import loop


def noisy_true_objective_factory(env: str, settings, noise_std: torch.Tensor, particles: int):
    """The true dynamics (an env with a torch step, e.g. pendulum) with Gaussian noise of
    `noise_std` (per observation dim) added to every next observation, the return averaged over
    `particles` noisy rollouts per candidate, as a probabilistic model's particles are; the
    noise comes from each env's planner generator."""
    cls = envs.env_class(env)

    def make(obs, histories, log_factors, generators):
        def noisy_step(state, action, factors):
            next_state = cls.true_step(state, action, factors)
            return next_state + torch.stack([torch.randn(next_state.shape[1:], generator=g)
                                             for g in generators]) * noise_std

        rollout = TrueRollout(noisy_step, cls.planning_reward, settings)

        def objective(actions):  # each candidate's particles side by side, then their mean
            n, p = actions.shape[:2]
            return rollout.returns(obs, actions.repeat_interleave(particles, dim=1)).reshape(n, p, particles).mean(-1)
        return objective
    return make


class ReseededPlanner:
    """An MPC whose samples come from generators seeded by (reset seed, planner seed) instead of
    the reset seed alone: the same initial states, other draws of the planner."""

    def __init__(self, mpc: MPC, planner_seed: int):
        self.mpc, self.planner_seed = mpc, planner_seed

    def reset(self, seeds):
        self.mpc.reset([derive_seed(int(s), "planner", self.planner_seed) for s in seeds])

    def act(self, obs, histories, log_factors):
        return self.mpc.act(obs, histories, log_factors)


class MbrlLibTruePlanner:
    """mbrl-lib's TrajectoryOptimizerAgent with its CEMOptimizer (the peer's settings), one agent
    per env, each planning in its env's true dynamics; agent i's samples come from a torch
    random state seeded by (reset seed, planner seed), kept apart from the others' (mbrl-lib
    draws from torch's global generator)."""

    def __init__(self, env: str, settings, act_dim: int, args, planner_seed: int):
        import mbrl.planning
        import omegaconf

        cls = envs.env_class(env)
        self.rollouts = [TrueRollout(cls.true_step, cls.planning_reward, [s]) for s in settings]
        self.agents = [mbrl.planning.TrajectoryOptimizerAgent(omegaconf.OmegaConf.create(mbrl_cem_config(args)),
                                                              [-1.0] * act_dim, [1.0] * act_dim,
                                                              planning_horizon=args.horizon, replan_freq=1)
                       for _ in settings]
        self.planner_seed, self.random_states = planner_seed, []

    def reset(self, seeds):
        self.random_states = []
        for agent, rollout, seed in zip(self.agents, self.rollouts, seeds, strict=True):
            agent.reset()
            agent.set_trajectory_eval_fn(lambda obs, actions, rollout=rollout: rollout.returns(
                torch.as_tensor(obs, dtype=torch.float32)[None], actions.float()[None])[0])
            torch.manual_seed(derive_seed(int(seed), "planner", self.planner_seed))
            self.random_states.append(torch.get_rng_state())

    def act(self, obs, histories, log_factors):
        actions = []
        for i, agent in enumerate(self.agents):
            torch.set_rng_state(self.random_states[i])
            actions.append(torch.as_tensor(agent.act(obs[i].numpy()), dtype=torch.float32))
            self.random_states[i] = torch.get_rng_state()
        return torch.stack(actions)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", default="pendulum")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2], help="the peer runs' seeds")
    parser.add_argument("--rounds", type=int, nargs="+", default=[8, 9])
    parser.add_argument("--planner-seeds", type=int, default=8)
    parser.add_argument("--failure-below", type=float, default=-1000.0)
    parser.add_argument("--rollout-noise", type=float, nargs="+",
                        help="plan in the true dynamics plus Gaussian noise of this std per observation dim, "
                             "over --particles rollouts (e.g. pendulum: 0.01 0.01 0.1)")
    parser.add_argument("--planner", choices=["ours", "mbrl-lib"], default="ours",
                        help="whose CEM plans in the true dynamics (mbrl-lib: its TrajectoryOptimizerAgent)")
    parser.add_argument("--episode-length", type=int, default=200)
    parser.add_argument("--iterations", type=int, default=9, help="as peer_pets.py's")
    parser.add_argument("--episodes-per-iteration", type=int, default=5, help="as peer_pets.py's")
    parser.add_argument("--epochs", type=int, default=50, help="as peer_pets.py's (part of the run's config)")
    add_model_and_planner_arguments(parser)
    args = parser.parse_args()
    if not all(1 <= r <= args.iterations for r in args.rounds):
        parser.error(f"--rounds: {args.rounds}; the peer runs' MPC rounds are 1 to --iterations ({args.iterations})")
    if args.planner_seeds < 1:
        parser.error(f"--planner-seeds: {args.planner_seeds}; at least 1")
    has_torch_step = envs.env_class(args.env).true_step is not None
    if args.rollout_noise is not None and not has_torch_step:
        parser.error(f"--rollout-noise needs an env with a torch step function; {args.env} has none")
    if args.planner == "mbrl-lib" and not has_torch_step:
        parser.error(f"--planner mbrl-lib needs an env with a torch step function; {args.env} has none")
    if args.planner == "mbrl-lib" and args.rollout_noise is not None:
        parser.error("--planner mbrl-lib plans in the noiseless true dynamics: drop --rollout-noise")
    torch.set_num_threads(args.threads)
    planner = planner_of(args, load_config(DEFAULT_CONFIG))
    setting = envs.unit_setting(args.env)
    probe = make_envs(args.env, [setting], 1)[0]
    act_dim, obs_dim = probe.action_space.shape[0], probe.observation_space.shape[0]
    noise_std = None
    if args.rollout_noise is not None:
        if len(args.rollout_noise) != obs_dim:
            parser.error(f"--rollout-noise: {len(args.rollout_noise)} values for {obs_dim} observation dims")
        noise_std = torch.tensor(args.rollout_noise, dtype=torch.float32)
    for seed in args.seeds:
        config = our_config(args.env, seed, args)
        for round_ in args.rounds:
            _, reset_seeds = loop.mpc_episodes(config, round_)
            settings = [setting] * len(reset_seeds)
            if args.planner == "mbrl-lib":
                planners = [MbrlLibTruePlanner(args.env, settings, act_dim, args, k) for k in range(args.planner_seeds)]
            else:
                objective = (true_objective_factory(args.env, settings) if args.rollout_noise is None
                             else noisy_true_objective_factory(args.env, settings, noise_std, args.particles))
                planners = [ReseededPlanner(MPC(objective, planner, act_dim), k) for k in range(args.planner_seeds)]
            runs = [run_episodes(make_envs(args.env, settings, args.episode_length), policy, reset_seeds,
                                 history_length=1, split="probe") for policy in planners]
            returns = np.array([[e.rewards.sum() for e in episodes] for episodes in runs])  # (planner seeds, episodes)
            print(f"seed {seed} round {round_}:")
            for i, obs in enumerate(e.observations[0] for e in runs[0]):  # the same initial states in every run
                print(f"  episode {i}: initial state {np.array2string(obs, precision=3)}  mean return "
                      f"{returns[:, i].mean():8.1f}  below {args.failure_below:g}: "
                      f"{int((returns[:, i] < args.failure_below).sum())} of {args.planner_seeds}", flush=True)


if __name__ == "__main__":
    main()
