"""true_dynamics planning speed in the MuJoCo envs: the batched simulator rollout per env.

    python benchmarks/simulator_rollout.py [--envs halfcheetah ...] [--population 200] [--horizon 30] [--iterations 5]
                                           [--threads 1] [--repeats 3]

For each env, SimulatorRollout.returns over (1 env x population candidates x horizon steps),
as the CEM objective calls it: the state rebuilt from an observation, one `mujoco.rollout`
call, observations and rewards of every step. Prints simulated env steps per second (the
fastest of `repeats` calls, after a warm-up) and what one planner step costs at that
population, horizon and number of CEM iterations.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

from hpm import envs
from hpm.planning.rollouts import SimulatorRollout


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--envs", nargs="+", default=["halfcheetah", "swimmer", "hopper", "ant", "slim_humanoid"])
    parser.add_argument("--population", type=int, default=200)
    parser.add_argument("--horizon", type=int, default=30)
    parser.add_argument("--iterations", type=int, default=5)
    parser.add_argument("--threads", type=int, default=1, help="MjData (threads) of the rollout")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    print(f"population {args.population}, horizon {args.horizon}, {args.iterations} CEM iterations, "
          f"{args.threads} thread(s)")
    print(f"{'env':>14} {'env steps/s':>12} {'s per planner step':>19}")
    for name in args.envs:
        cls = envs.env_class(name)
        setting = {p: 1.0 for p in cls.parameters}
        env = envs.make(name, setting)
        obs, _ = env.reset(seed=0)
        rollout = SimulatorRollout([envs.make(name, setting)], cls.reward, args.threads)
        rng = np.random.default_rng(0)
        actions = torch.as_tensor(rng.uniform(-1, 1, (1, args.population, args.horizon, env.action_space.shape[0])),
                                  dtype=torch.float32)
        observation = torch.as_tensor(obs, dtype=torch.float32)[None]
        rollout.returns(observation, actions)  # warm-up
        best = float("inf")
        for _ in range(args.repeats):
            start = time.perf_counter()
            rollout.returns(observation, actions)
            best = min(best, time.perf_counter() - start)
        rate = args.population * args.horizon / best
        print(f"{name:>14} {rate:>12.0f} {best * args.iterations:>19.2f}")


if __name__ == "__main__":
    main()
