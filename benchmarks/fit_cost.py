"""What one gradient step of each method's fit costs, and what a training budget therefore
costs at a data volume: the figures a preset's budget is sized from.

    python benchmarks/fit_cost.py --methods tmcl cadm ria hpm --transitions 40000 \
        --epochs 10 --iterations 2 [--hidden 200 --layers 4] [--threads 1] [--fit-epochs 1] \
        [--rounds 3] [--similarity-refresh 10] [--matmul blas onednn]

Fits on random-action data of `--env` (11 training settings, `--episodes` each) as the train
stage does (the paper's config.yaml with the model size given), times `--rounds` fits of
`--fit-epochs` epochs over that data (4,400 transitions by default) after a warm-up epoch, and
prints seconds per step of the fastest round (as the matmul reference is the fastest of its
rounds: on a shared machine the slower rounds measure the neighbours), the steps of one epoch
over `--transitions` transitions (the train stage's sampler: transitions / batch), and the fit
time of `--iterations` x `--epochs` epochs at that volume.
Per method also the matmul FLOPs of one step, forward and backward (hpm.training.cost: torch's
FlopCounterMode over the warm-up epoch), the rate they run at, and that rate as a fraction of a
float32 2048^2 matmul on the same threads in the same run (planner_throughput.matmul_rate: the
faster of torch's and oneDNN's, both printed). `--matmul blas onednn` times every method with
each float32 kernel (hpm.matmul), their rounds interleaved.
Beside them, per method, the ceiling its dynamics MLP sets: the matmuls of one step of that MLP
alone (forward, weight gradients, and input gradients but the first layer's, at the batch's rows
per member, nothing else; in the kernel of the row: torch's bmm, or oneDNN's linear member by
member as hpm.matmul calls it), their rate, and the step's rate as a fraction of it. That
ceiling is the whole step's for vanilla, oracle, TMCL and CaDM; RIA's and HPM's relational
passes run at other row counts.
A line after the table times torch's SiLU and its backward per element at one hidden layer's
shape (the step's rows), the largest cost of a step beside the matmuls.
The MPC episodes a training run also collects are not in these figures
(benchmarks/planner_throughput.py times the planner).
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np
import torch
from model_layers import seconds_per_call  # beside this script
from planner_throughput import cpu_model, matmul_rate

from hpm import matmul as hpm_matmul
from hpm import pipeline
from hpm.config import DEFAULT_CONFIG, load_config
from hpm.data.transitions import TransitionSet
from hpm.interaction import collect_random_episodes
from hpm.training import loop
from hpm.training.cost import fit_step_flops


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", default="pendulum")
    parser.add_argument("--episode-length", type=int, default=200, help="of the benchmark's random-action episodes")
    parser.add_argument("--episodes", type=int, default=2,
                        help="random-action episodes per training setting: HPM's step costs in proportion to "
                             "the trajectories (it compares every trajectory prototype with every other)")
    parser.add_argument("--methods", nargs="+", default=["tmcl", "cadm", "ria", "hpm"])
    parser.add_argument("--transitions", type=int, default=40000, help="the data volume an epoch covers")
    parser.add_argument("--epochs", type=int, default=10)
    parser.add_argument("--iterations", type=int, default=2)
    parser.add_argument("--hidden", type=int, default=200)
    parser.add_argument("--layers", type=int, default=4)
    parser.add_argument("--fit-epochs", type=int, default=1,
                        help="timed epochs over the benchmark's data (4,400 transitions by default: 18 steps)")
    parser.add_argument("--rounds", type=int, default=3, help="timed fits per method; the fastest is reported")
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--matmul", nargs="+", default=None, choices=["blas", "onednn"],
                        help="time every method with each of these float32 matmul kernels (hpm.matmul; "
                             "default: the one this CPU uses)")
    parser.add_argument("--similarity-refresh", type=int, default=None,
                        help="also time hpm with this similarity_refresh (as the method hpm_refresh<N>)")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    paper = load_config(DEFAULT_CONFIG)
    if args.similarity_refresh is not None:
        refreshed = f"hpm_refresh{args.similarity_refresh}"
        paper["method_table"][refreshed] = {**paper["method_table"]["hpm"],
                                            "similarity_refresh": args.similarity_refresh}
        args.methods.append(refreshed)
    settings = pipeline.env_settings(paper, args.env, "train")
    files = [collect_random_episodes(args.env, "train", s, args.episodes, args.episode_length, 0) for s in settings]
    print(f"{args.env}, threads {args.threads}, model {args.layers} x {args.hidden}, "
          f"batch {paper['training']['batch_size']}, {args.transitions} transitions per epoch, "
          f"{args.iterations} x {args.epochs} epochs")
    references = {"torch": matmul_rate(2048, dtype=torch.float32, kernel="torch")}
    if hpm_matmul.onednn_available():
        references["onednn"] = matmul_rate(2048, dtype=torch.float32, kernel="onednn")
    reference = max(references.values())
    print(f"cpu: {cpu_model()}; float32 matmul 2048^2 on {args.threads} thread(s): "
          + ", ".join(f"{kernel} {rate / 1e9:.1f} GFLOP/s" for kernel, rate in references.items())
          + f"; the fraction is of the fastest ({reference / 1e9:.1f})")
    backends = args.matmul or [hpm_matmul.backend()]
    print(f"{'method':>8} {'matmul':>7} {'s/step':>8} {'steps/epoch':>12} {'s/epoch':>8} {'fit s':>8} "
          f"{'GFLOP/step':>11} {'GFLOP/s':>8} {'of matmul':>10} {'MLP bmm GFLOP/s':>16} {'of MLP bmm':>11}")
    for method in args.methods:
        rows = time_method(args, paper, files, method, backends, reference)  # the same for every method
    members = paper["model"]["ensemble_size"]
    forward, backward = silu_seconds_per_element(members, rows, args.hidden)
    silu_per_step = (forward + backward) * members * rows * args.hidden * args.layers
    print(f"SiLU at {members} x {rows} rows x {args.hidden}: forward {forward * 1e9:.2f} ns, backward "
          f"{backward * 1e9:.2f} ns per element; {silu_per_step * 1e3:.1f} ms per step of the model's "
          f"{args.layers} hidden layers")


def time_method(args, paper, files, method: str, backends: list[str], reference: float) -> int:
    """Seconds per step with each matmul backend, their rounds interleaved (a drift of the
    machine's speed hits every backend alike); a world per backend, trained alike. Returns the
    step's rows per ensemble member."""
    config = pipeline.train_config(paper, args.env, method, 0,
                                   dynamics=pipeline.dynamics_config(paper, hidden=args.hidden, layers=args.layers))
    data = TransitionSet.from_episodes(files, config.history_length)
    sampler = loop.SegmentSampler(data, config, config.dynamics.ensemble_size)
    steps_per_epoch = max(1, args.transitions // sampler.rows_per_member)
    fits, fastest, flops = {}, dict.fromkeys(backends, float("inf")), 0.0
    for backend in backends:
        hpm_matmul.set_backend(backend)
        world = loop.build_world(config, data.observations.shape[1], data.actions.shape[1], data.num_trajectories)
        optimizer = loop.make_optimizer(world, config)
        flops = fit_step_flops(world, optimizer, data, config, np.random.default_rng(0))  # and the warm-up epoch
        fits[backend] = (world, optimizer)
    weights = [layer.weight for layer in world.dynamics.net.layers]
    ceilings = {backend: mlp_matmul_rate(weights, sampler.rows_per_member, backend) for backend in backends}
    for round_ in range(args.rounds):
        for backend, (world, optimizer) in fits.items():
            hpm_matmul.set_backend(backend)
            started = time.perf_counter()
            loop.fit(world, optimizer, data, dataclasses.replace(config, epochs=args.fit_epochs),
                     np.random.default_rng(1 + round_), iteration=1)
            fastest[backend] = min(fastest[backend], time.perf_counter() - started)
    for backend, seconds in fastest.items():
        per_step = seconds / (sampler.steps_per_epoch * args.fit_epochs)
        fit_seconds = per_step * steps_per_epoch * args.epochs * args.iterations
        rate, ceiling = flops / per_step, ceilings[backend]
        print(f"{method:>8} {backend:>7} {per_step:>8.3f} {steps_per_epoch:>12} {per_step * steps_per_epoch:>8.1f} "
              f"{fit_seconds:>8.0f} {flops / 1e9:>11.3f} {rate / 1e9:>8.1f} {rate / reference:>9.0%} "
              f"{ceiling / 1e9:>16.1f} {rate / ceiling:>10.0%}")
    return sampler.rows_per_member


def silu_seconds_per_element(members: int, rows: int, width: int) -> tuple[float, float]:
    """Seconds per element of torch's SiLU and of its backward on one hidden layer's
    pre-activations (unit normal, the scale a trained model sees)."""
    generator = torch.Generator().manual_seed(0)
    pre_activation = torch.randn(members, rows, width, generator=generator)
    grad = torch.randn(members, rows, width, generator=generator)
    forward = seconds_per_call(lambda: torch.nn.functional.silu(pre_activation), calls=500)
    backward = seconds_per_call(lambda: torch.ops.aten.silu_backward(grad, pre_activation), calls=500)
    return forward / pre_activation.numel(), backward / pre_activation.numel()


def mlp_matmul_rate(weights: list[torch.Tensor], rows: int, backend: str = "blas", calls: int = 20,
                    rounds: int = 5) -> float:
    """FLOP rate of the matmuls one fit step runs through an ensemble MLP with these layer
    weights (E, in, out), at `rows` per member, and nothing else: each layer's forward product
    and weight gradient, and the input gradient of every layer but the first (the model's inputs
    need none), in `backend`'s kernel as the fit calls it (hpm.matmul: torch's bmm, or oneDNN's
    linear member by member, its transposed operands included). The fastest of `rounds` averages
    over `calls` (model_layers.seconds_per_call)."""
    generator = torch.Generator().manual_seed(0)
    members = weights[0].shape[0]
    weights = [w.detach() for w in weights]
    inputs = [torch.randn(members, rows, w.shape[1], generator=generator) for w in weights]
    output_grads = [torch.randn(members, rows, w.shape[2], generator=generator) for w in weights]
    layer_flops = [2 * members * rows * w.shape[1] * w.shape[2] for w in weights]
    flops = 2 * sum(layer_flops) + sum(layer_flops[1:])

    def bmm_step() -> None:
        for x, w in zip(inputs, weights, strict=True):
            torch.bmm(x, w)
        for x, grad in zip(inputs, output_grads, strict=True):
            torch.bmm(x.transpose(1, 2), grad)
        for w, grad in zip(weights[1:], output_grads[1:], strict=True):
            torch.bmm(grad, w.transpose(1, 2))

    def onednn_step() -> None:
        for e in range(members):
            for x, w in zip(inputs, weights, strict=True):
                hpm_matmul.onednn_linear(x[e], w[e].t())
            for x, grad in zip(inputs, output_grads, strict=True):
                hpm_matmul.onednn_linear(x[e].t(), grad[e].t())
            for w, grad in zip(weights[1:], output_grads[1:], strict=True):
                hpm_matmul.onednn_linear(grad[e], w[e])

    return flops / seconds_per_call(onednn_step if backend == "onednn" else bmm_step, calls, rounds)


if __name__ == "__main__":
    main()
