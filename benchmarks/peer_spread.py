r"""How much spread the two peers' pendulum models give their rollouts where the episodes start:
the runs kept by `benchmarks/peer_pets.py --env pendulum --keep DIR` (this project's model after its last fit,
mbrl-lib's after its last fit), at the hanging states the env resets to (angle within pi/8 of
the bottom, angular velocity -0.2, 0, 0.2) and actions -1, 0, 1.

    /tmp/mbrl-venv/bin/python benchmarks/peer_spread.py --keep DIR [--seeds 0] [--hidden 128 --layers 3]

Prints per system and seed, per observation dim (cos, sin, angular velocity) in the env's units:
the predicted standard deviation of the next-state delta (the Gaussian heads', averaged over the
members), the spread of the members' mean predictions (their standard deviation), and the error
of the members' mean prediction against the true step (root mean square). The particles of a
rollout draw from the first and are carried apart by the second; the third is the model's bias
there. Runs in the
throwaway mbrl-lib venv (benchmarks/peer_mbrl.py's docstring has the recipe).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import torch
from peer_pets import kept_directory, mbrl_model_config  # beside this script

from hpm import envs
from hpm.world import load_world


def hanging_grid() -> tuple[torch.Tensor, torch.Tensor]:
    """Observations (cos, sin, angular velocity) and actions over the env's reset range."""
    pendulum = envs.env_class("pendulum")
    speed = pendulum.start_speed
    rows = [(t, v, a) for t in torch.linspace(*pendulum.start_angles, 9).tolist()
            for v in (-speed, 0.0, speed) for a in (-1.0, 0.0, 1.0)]
    obs = torch.tensor([[math.cos(t), math.sin(t), v] for t, v, _ in rows])
    return obs, torch.tensor([[a] for *_, a in rows])


def ours(run_dir: Path, obs: torch.Tensor, actions: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Members' mean deltas and predicted stds (E, B, obs_dim), in the env's units."""
    world, _ = load_world(run_dir / "model.pt")
    dynamics = world.dynamics
    e = dynamics.ensemble_size
    with torch.no_grad():
        mean, logvar = dynamics(obs.expand(e, -1, -1), actions.expand(e, -1, -1), torch.zeros(e, len(obs), 0))
    scale = dynamics.delta_normalizer.std
    return dynamics.delta_normalizer.denormalize(mean), torch.exp(0.5 * logvar) * scale


def theirs(run_dir: Path, obs: torch.Tensor, actions: torch.Tensor, args) -> tuple[torch.Tensor, torch.Tensor]:
    """The same from mbrl-lib's saved GaussianMLP and input normaliser (targets are raw deltas)."""
    import hydra.utils
    import mbrl.util.math
    import omegaconf

    inputs = obs.shape[1] + actions.shape[1]
    model = hydra.utils.instantiate(omegaconf.OmegaConf.create(mbrl_model_config(args, inputs, obs.shape[1])))
    model.load(run_dir)
    normalizer = mbrl.util.math.Normalizer(inputs, "cpu", dtype=torch.double)
    normalizer.load(run_dir)
    x = normalizer.normalize(torch.cat([obs, actions], -1).double()).float()
    with torch.no_grad():
        mean, logvar = model._default_forward(x)  # every member, no propagation
    return mean, torch.exp(0.5 * logvar)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--keep", required=True, help="peer_pets.py's --keep folder")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0])
    parser.add_argument("--hidden", type=int, default=128)
    parser.add_argument("--layers", type=int, default=3)
    args = parser.parse_args()
    obs, actions = hanging_grid()
    unit = {name: torch.ones(len(obs)) for name in envs.env_class("pendulum").parameters}
    true_delta = envs.env_class("pendulum").true_step(obs, actions, unit) - obs
    for seed in args.seeds:
        for system in ("ours", "mbrl-lib"):
            run_dir = kept_directory(args, "pendulum", system, seed)
            if not run_dir.is_dir():
                parser.error(f"--keep: no kept run {run_dir}")
            mean, std = ours(run_dir, obs, actions) if system == "ours" else theirs(run_dir, obs, actions, args)
            predicted = " ".join(f"{x:.4f}" for x in std.mean((0, 1)).tolist())
            spread = " ".join(f"{x:.4f}" for x in mean.std(0).mean(0).tolist())
            error = " ".join(f"{x:.4f}" for x in (mean.mean(0) - true_delta).pow(2).mean(0).sqrt().tolist())
            print(f"seed {seed} {system:8s} predicted std (cos, sin, ang. velocity) {predicted}   "
                  f"members' spread {spread}   error of the mean {error}")


if __name__ == "__main__":
    main()
