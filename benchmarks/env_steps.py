"""Environment steps per second: each hpm env beside the bare gymnasium env it wraps.

    python benchmarks/env_steps.py [--steps 5000] [--repeats 7]

"bare make" is `gymnasium.make(id, **same kwargs)` (the wrapper stack a user gets);
"bare unwrapped" is its `.unwrapped` core. Our wrapper adds action rescaling, the
x-velocity observation and its own episode counter; its overhead is reported against both.
Best of `repeats` timings, on one core.
"""

from __future__ import annotations

import argparse
import platform
import time

import gymnasium
import numpy as np
import torch

import hpm.envs as envs
from hpm.config import DEFAULT_CONFIG, load_config

EPISODE_LENGTHS = load_config(DEFAULT_CONFIG)["episode_length"]  # the paper's


def steps_per_second(env, actions, episode_length) -> float:
    env.reset(seed=0)
    start = time.perf_counter()
    for i, action in enumerate(actions):
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated or (i + 1) % episode_length == 0:
            env.reset()
    return len(actions) / (time.perf_counter() - start)


def best(fn, repeats):
    return max(fn() for _ in range(repeats))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--steps", type=int, default=5000)
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()
    torch.set_num_threads(1)
    print(f"machine: {platform.processor() or platform.machine()}, python {platform.python_version()}, "
          f"gymnasium {gymnasium.__version__}, steps {args.steps}, best of {args.repeats}")
    print(f"{'env':<14} {'hpm':>10} {'bare make':>10} {'unwrapped':>10} {'vs make':>8} {'vs unwr.':>9}")
    for name in envs.ENV_NAMES:
        cls = envs.env_class(name)
        ours = envs.make(name, {p: 1.0 for p in cls.parameters})
        length = EPISODE_LENGTHS[name]
        gym_id = getattr(cls, "gym_id", "Pendulum-v1")
        kwargs = getattr(cls, "gym_kwargs", {})
        bare = gymnasium.make(gym_id, max_episode_steps=length, **kwargs)
        rng = np.random.default_rng(0)
        unit = rng.uniform(-1, 1, size=(args.steps, ours.action_space.shape[0]))
        low, high = bare.action_space.low, bare.action_space.high
        native = (low + (unit + 1) / 2 * (high - low)).astype(bare.action_space.dtype)
        hpm_rate = best(lambda: steps_per_second(ours, unit, length), args.repeats)
        make_rate = best(lambda: steps_per_second(bare, native, length), args.repeats)
        core_rate = best(lambda: steps_per_second(bare.unwrapped, native, length), args.repeats)
        print(f"{name:<14} {hpm_rate:>10.0f} {make_rate:>10.0f} {core_rate:>10.0f} "
              f"{100 * (make_rate / hpm_rate - 1):>7.1f}% {100 * (core_rate / hpm_rate - 1):>8.1f}%")


if __name__ == "__main__":
    main()
