"""The ensemble MLP's output layer in MKL: what a narrow product costs, and what the same
product computed transposed would give.

    python benchmarks/narrow_products.py [--envs pendulum halfcheetah] [--rows 240 2048] \
        [--hidden 200] [--layers 4] [--members 5] [--threads 1] [--step-rounds 8]

The output layer of the dynamics model maps the last hidden layer to 2 x obs_dim columns (the
probabilistic heads: 6 for pendulum, 36 for halfcheetah). Per env and per rows per ensemble
member (240: a fit step's batch; 2,048: RIA's direct effect; the planner's passes are larger),
the layer's forward product bmm(x, W) and its weight gradient bmm(x^T, g), as the fit computes
them (hpm.models.networks.EnsembleLinear and autograd's bmm backward), beside the same products
computed transposed, bmm(W^T, x^T)^T and bmm(g^T, x)^T: time (the fastest of 5 averages of 100
calls), GFLOP/s, and whether the transposed form gives the same bytes (MKL picks its kernel by
the shape, and kernels sum in different orders). Everything runs in BLAS (hpm.matmul's `blas`,
whatever this CPU's default): the products are torch's bmm, and the fit step takes them only in
BLAS. Then one fit step of vanilla at the paper's model on `--envs`' first env (pendulum by
default), with the output layer computed as the fit does and transposed, their rounds
interleaved: what the product's difference comes to in a step. The float32 2048^2 matmul of the
same run is the reference (planner_throughput.matmul_rate).
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np
import torch
from model_layers import seconds_per_call  # beside this script
from planner_throughput import cpu_model, matmul_rate

from hpm import envs, pipeline
from hpm import matmul as hpm_matmul
from hpm.config import DEFAULT_CONFIG, load_config
from hpm.data.transitions import TransitionSet
from hpm.interaction import collect_random_episodes
from hpm.models import networks
from hpm.training import loop


def output_width(env: str) -> int:
    return 2 * envs.make(env, envs.unit_setting(env)).observation_space.shape[0]


def same_bytes(a: torch.Tensor, b: torch.Tensor) -> bool:
    return torch.equal(a.contiguous().view(torch.int32), b.contiguous().view(torch.int32))


def products(members: int, rows: int, hidden: int, width: int) -> dict[str, tuple[float, float, bool]]:
    """Seconds of the plain and the transposed form of the output layer's forward product and
    weight gradient, and whether the two give the same bytes."""
    generator = torch.Generator().manual_seed(0)
    x = torch.randn(members, rows, hidden, generator=generator)
    weight = torch.randn(members, hidden, width, generator=generator)
    grad = torch.randn(members, rows, width, generator=generator)
    forms = {"forward": (lambda: torch.bmm(x, weight), lambda: torch.bmm(weight.mT, x.mT).mT),
             "weight grad": (lambda: torch.bmm(x.mT, grad), lambda: torch.bmm(grad.mT, x).mT)}
    return {name: (seconds_per_call(plain, 100), seconds_per_call(transposed, 100), same_bytes(plain(), transposed()))
            for name, (plain, transposed) in forms.items()}


def transposed_forward(self, x: torch.Tensor) -> torch.Tensor:
    """EnsembleLinear.forward with a layer of under 12 columns computed as (W^T x^T)^T; its
    backward then computes the weight gradient as (g^T x)^T."""
    if self.weight.shape[-1] < 12:
        return torch.bmm(self.weight.mT, x.mT).mT.add_(self.bias)
    return torch.bmm(x, self.weight).add_(self.bias)


def step_seconds(env: str, hidden: int, layers: int, rounds: int) -> dict[str, float]:
    """Seconds per vanilla fit step with the model's own and the transposed output layer."""
    paper = load_config(DEFAULT_CONFIG)
    files = [collect_random_episodes(env, "train", s, 2, 200, 0) for s in pipeline.env_settings(paper, env, "train")]
    config = pipeline.train_config(paper, env, "vanilla", 0,
                                   dynamics=pipeline.dynamics_config(paper, hidden=hidden, layers=layers))
    data = TransitionSet.from_episodes(files, config.history_length)
    one_epoch = dataclasses.replace(config, epochs=1)
    steps = loop.SegmentSampler(data, config, config.dynamics.ensemble_size).steps_per_epoch
    own = networks.EnsembleLinear.forward
    forms = {"own": own, "transposed": transposed_forward}
    fits = {}
    for name in forms:
        world = loop.build_world(config, data.observations.shape[1], data.actions.shape[1], data.num_trajectories)
        fits[name] = (world, loop.make_optimizer(world, config))
    best = dict.fromkeys(forms, float("inf"))
    try:
        for round_ in range(rounds + 1):  # round 0 warms up
            for name, (world, optimizer) in fits.items():
                networks.EnsembleLinear.forward = forms[name]
                start = time.perf_counter()
                loop.fit(world, optimizer, data, one_epoch, np.random.default_rng(round_), iteration=1)
                if round_:
                    best[name] = min(best[name], (time.perf_counter() - start) / steps)
    finally:
        networks.EnsembleLinear.forward = own
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--envs", nargs="+", default=["pendulum", "halfcheetah"])
    parser.add_argument("--rows", nargs="+", type=int, default=[240, 2048], help="rows per ensemble member")
    parser.add_argument("--hidden", type=int, default=200)
    parser.add_argument("--layers", type=int, default=4, help="hidden layers of the step's model")
    parser.add_argument("--members", type=int, default=5)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--step-rounds", type=int, default=8, help="timed epochs per form; 0 skips the step")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    hpm_matmul.set_backend("blas")  # the fit's ensemble layers as torch's bmm (EnsembleLinear.forward)
    reference = matmul_rate(2048, dtype=torch.float32, kernel="torch")
    print(f"cpu: {cpu_model()}; threads {args.threads}; ensemble layers in BLAS (set here); "
          f"float32 matmul 2048^2: {reference / 1e9:.1f} GFLOP/s")
    print(f"{'env':>12} {'columns':>7} {'rows':>5} {'product':>12} {'own us':>7} {'GFLOP/s':>8} "
          f"{'transposed us':>14} {'GFLOP/s':>8} {'same bytes':>10}")
    for env in args.envs:
        width = output_width(env)
        for rows in args.rows:
            flops = 2 * args.members * rows * args.hidden * width
            for name, (own, transposed, same) in products(args.members, rows, args.hidden, width).items():
                print(f"{env:>12} {width:>7} {rows:>5} {name:>12} {own * 1e6:>7.0f} {flops / own / 1e9:>8.1f} "
                      f"{transposed * 1e6:>14.0f} {flops / transposed / 1e9:>8.1f} {str(same):>10}")
    if args.step_rounds:
        seconds = step_seconds(args.envs[0], args.hidden, args.layers, args.step_rounds)
        change = seconds["transposed"] / seconds["own"] - 1
        print(f"vanilla fit step (an epoch's time over its steps), {args.envs[0]}, {args.layers} x {args.hidden}, "
              f"fastest of {args.step_rounds} epochs each, interleaved: own {seconds['own'] * 1e3:.2f} ms, output "
              f"layer transposed {seconds['transposed'] * 1e3:.2f} ms ({abs(change):.1%} "
              f"{'slower' if change > 0 else 'faster'})")


if __name__ == "__main__":
    main()
