"""What planning in the true dynamics does in an env with a free-floating torso (ant, slim_humanoid):
the motion behind the true_dynamics end of the gap a learned agent is measured against.

    python benchmarks/reference_gait.py [--env ant] [--setting 1.0] [--steps 200] [--seed 123] \
        [--horizon 15 --population 60 --elites 12 --cem-iterations 3] [--every 10]

One episode with the planner (default: the quick and figure4 presets' CEM) in the env's own
simulator at one setting (every parameter at --setting). Prints, every --every steps, the
forward velocity, the torso's height and how upright it is (the z component of its up axis: 1
upright, 0 on its side, -1 upside down), then the return, the height's range, the share of steps
with the torso tilted past 90 degrees and the share inside the env's alive-bonus height range.
The observations are [x-velocity, qpos[2:], qvel] (docs/environments.md): qpos[2] is the
torso's height and qpos[3:7] its orientation quaternion (w, x, y, z).
"""

from __future__ import annotations

import argparse

import mujoco
import numpy as np
import torch
from learning_diagnostics import add_planner_arguments, planner_of  # beside this script

from hpm import envs
from hpm.config import DEFAULT_CONFIG, load_config
from hpm.interaction import make_envs, run_episodes
from hpm.planning.mpc import MPC, true_objective_factory


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", default="ant")
    parser.add_argument("--setting", type=float, default=1.0, help="the factor of every parameter")
    parser.add_argument("--steps", type=int, default=200)
    parser.add_argument("--seed", type=int, default=123, help="the reset's seed")
    parser.add_argument("--every", type=int, default=10, help="print every this many steps")
    add_planner_arguments(parser)
    args = parser.parse_args()
    torch.set_num_threads(1)
    cls = envs.env_class(args.env)
    setting = {name: args.setting for name in cls.parameters}
    batch = make_envs(args.env, [setting], args.steps)
    model = batch[0].base.model
    if model.jnt_type[0] != mujoco.mjtJoint.mjJNT_FREE:
        parser.error(f"--env {args.env}: its torso is not free-floating (no height and orientation to report)")
    mpc = MPC(true_objective_factory(args.env, [setting]), planner_of(args, load_config(DEFAULT_CONFIG)),
              batch[0].action_space.shape[0])
    episode = run_episodes(batch, mpc, [args.seed], history_length=1)[0]
    obs, rewards = episode.observations, episode.rewards
    height, x, y = obs[:, 1], obs[:, 3], obs[:, 4]  # the quaternion (w, x, y, z) is obs[:, 2:6]
    upright = 1 - 2 * (x**2 + y**2)  # the z component of the torso's up axis, from the unit quaternion
    print(f"{args.env} at factor {args.setting}: CEM horizon {args.horizon}, population {args.population}, "
          f"{args.elites} elites, {args.cem_iterations} iterations, in the true dynamics")
    print(f"{'step':>5} {'x-velocity':>11} {'height':>7} {'upright':>8} {'reward':>7}")
    for t in range(0, len(obs), args.every):
        print(f"{t:>5} {obs[t, 0]:>11.2f} {height[t]:>7.2f} {upright[t]:>8.2f} {rewards[t]:>7.2f}")
    low, high = cls.healthy_z_range
    print(f"return {rewards.sum():.1f} over {len(rewards)} steps (mean x-velocity {obs[:, 0].mean():.2f}); height "
          f"{height.min():.2f} to {height.max():.2f}; tilted past 90 degrees in {np.mean(upright < 0):.0%} of the "
          f"steps; in the alive-bonus range ({low} <= height <= {high}) in "
          f"{np.mean((height >= low) & (height <= high)):.0%}")


if __name__ == "__main__":
    main()
