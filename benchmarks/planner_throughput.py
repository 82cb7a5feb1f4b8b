"""Planner throughput at the paper's settings, batched over N environments.

    python benchmarks/planner_throughput.py [--env halfcheetah] [--batches 1 8 64] [--steps 2] [--device cuda]
        [--precision float32 bfloat16] [--matmul blas onednn]

For each N (fastest of --steps planner steps): environment steps per second of MPC (CEM:
horizon 30, population 200, 50 elites, 5 iterations, 20 particles over an ensemble of 5,
4 x 200 swish model, z of size 10), the
time spent inside the model's forward passes, their achieved FLOP rate, and that rate as a
fraction of a dense matmul's rate in the same number format (planner.precision: the model's
MLP in float32 or bfloat16), measured in the same run, on the same device; for float32 on
the CPU the faster of torch's matmul and oneDNN's, and `--matmul` times the planner with each
float32 kernel (hpm.matmul). The CPU's model
and its bfloat16 flags are printed first: without them torch emulates bfloat16. The
model is untrained: throughput does not depend on its weights. On a GPU each model call is
bracketed by a synchronisation, so that its time is the kernels' and not their launch.
"""

from __future__ import annotations

import argparse
import time
from functools import partial

import numpy as np
import torch

from hpm import envs, pipeline, precision
from hpm import matmul as hpm_matmul
from hpm.config import DEFAULT_CONFIG, load_config
from hpm.device import resolve_device
from hpm.methods import Dims
from hpm.planning.mpc import MPC, ModelObjectiveFactory
from hpm.world import WorldModel


def synchronize(device: torch.device) -> None:
    if device.type == "cuda":
        torch.cuda.synchronize(device)


def matmul_rate(n: int = 2048, repeats: int = 5, rounds: int = 5, device: torch.device | str = "cpu",
                dtype: torch.dtype = torch.float32, kernel: str = "fastest") -> float:
    """FLOP rate of an n x n matmul in `dtype`: the fastest of `rounds` averages over `repeats`
    products. The fastest, like the planner's fastest step: on a shared machine the slower
    rounds measure the neighbours, and a low reference would flatter the fractions.
    `kernel`: "torch" (torch's own matmul: MKL for float32 on the CPU), "onednn" (oneDNN's,
    float32 on the CPU only: hpm.matmul) or "fastest", the faster of the two where both run,
    as the models take oneDNN where it is faster (on AMD CPUs with AVX-512)."""
    device = torch.device(device)
    onednn = device.type == "cpu" and dtype == torch.float32 and hpm_matmul.onednn_available()
    if kernel == "fastest":
        kernels = ["torch", "onednn"] if onednn else ["torch"]
        return max(matmul_rate(n, repeats, rounds, device, dtype, k) for k in kernels)
    a, b = torch.randn(n, n, device=device, dtype=dtype), torch.randn(n, n, device=device, dtype=dtype)
    if kernel == "onednn":
        if not onednn:
            raise ValueError("the oneDNN reference is float32 on a CPU with torch's oneDNN linear op")
        product = partial(hpm_matmul.onednn_linear, a, b.t())
    else:
        product = partial(torch.matmul, a, b)
    product()
    best = float("inf")
    for _ in range(rounds):
        synchronize(device)
        start = time.perf_counter()
        for _ in range(repeats):
            product()
        synchronize(device)
        best = min(best, time.perf_counter() - start)
    return 2 * n**3 * repeats / best


def forward_flops(world: WorldModel, rows: int) -> float:
    """Multiply-adds x 2 of every linear layer of the ensemble MLP, for `rows` inputs in all
    (each row passes through one member)."""
    total = 0
    for module in world.dynamics.net.modules():
        if hasattr(module, "weight") and module.weight.dim() == 3:
            total += 2 * module.weight.shape[1] * module.weight.shape[2]
    return total * rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--env", default="halfcheetah")
    parser.add_argument("--batches", type=int, nargs="+", default=[1, 8, 64])
    parser.add_argument("--steps", type=int, default=3,
                        help="env steps timed per batch size, after one warm-up; the fastest is reported")
    parser.add_argument("--threads", type=int, default=torch.get_num_threads())
    parser.add_argument("--rows-per-pass", type=int, default=0, help="rows of one model pass (0: all envs at once)")
    parser.add_argument("--device", default="cpu", help="cpu, cuda, or auto (the config's device values)")
    parser.add_argument("--matmul-size", type=int, default=2048, help="n of the n x n reference matmul")
    parser.add_argument("--precision", nargs="+", default=["float32"], choices=["float32", "bfloat16"],
                        help="the planner model's number formats to time (bfloat16 runs emulated, and slowly, "
                             "on a CPU without native bfloat16)")
    parser.add_argument("--matmul", nargs="+", choices=["blas", "onednn"], default=None,
                        help="the float32 matmul kernels to measure (hpm.matmul; default: the one this CPU uses)")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    device = resolve_device(args.device)
    flags = precision.cpu_flags()
    print(f"cpu: {cpu_model()}; bfloat16 flags: "
          f"{' '.join(sorted(set(precision.NATIVE_BFLOAT16_FLAGS) & flags)) or 'none'}"
          f"; torch {torch.__version__}, capability {torch.backends.cpu.get_cpu_capability()}")
    for name in args.precision:
        for kernel in args.matmul or [hpm_matmul.backend()]:
            hpm_matmul.set_backend(kernel)
            measure(args, device, getattr(torch, name))


def cpu_model() -> str:
    for line in open("/proc/cpuinfo"):
        if line.startswith("model name"):
            return line.split(":", 1)[1].strip()
    return "unknown"


def measure(args, device: torch.device, dtype: torch.dtype) -> None:
    paper = load_config(DEFAULT_CONFIG)
    cem, particles = pipeline.planner_config(paper), 20  # the paper's planner
    cls = envs.env_class(args.env)
    env = envs.make(args.env, envs.unit_setting(args.env))
    obs_dim, act_dim = env.observation_space.shape[0], env.action_space.shape[0]
    world = WorldModel(Dims(obs_dim, act_dim, len(cls.parameters), 10), "context", {"context_dim": 10},
                       pipeline.dynamics_config(paper))
    world.to(device).eval()
    peak = matmul_rate(args.matmul_size, device=device, dtype=dtype)
    print(f"env {args.env}, device {device}, threads {args.threads}, "
          f"rows per pass {args.rows_per_pass or 'all'}, precision {precision.precision_name(dtype)}, "
          f"float32 matmul kernel {hpm_matmul.backend()}, "
          f"dense {args.matmul_size}^2 matmul in it: {peak / 1e9:.1f} GFLOP/s")
    print(f"{'envs':>5} {'steps/s':>9} {'s/step':>8} {'model s/step':>12} {'GFLOP/s':>8} {'of matmul':>9} "
          f"{'overhead':>9}")
    for n in args.batches:
        model_time = [0.0]

        def timed(*a, **k):
            synchronize(device)
            start = time.perf_counter()
            out = forward(*a, **k)
            synchronize(device)
            model_time[0] += time.perf_counter() - start
            return out

        factory = ModelObjectiveFactory(world, args.env, particles, args.rows_per_pass, dtype)
        planning = factory.rollout.dynamics  # the model the planner calls (a bfloat16 copy, or the model itself)
        forward = planning.predict_next
        planning.predict_next = timed
        mpc = MPC(factory, cem, act_dim, device)
        mpc.reset(list(range(n)))
        obs = torch.as_tensor(np.stack([env.reset(seed=i)[0] for i in range(n)]), dtype=torch.float32)
        histories = torch.zeros(n, 10, obs_dim + act_dim)
        log_factors = torch.zeros(n, len(cls.parameters))
        mpc.act(obs, histories, log_factors)  # warm-up
        timings = []  # (step time, model time) per step; the fastest step is reported (least disturbed)
        for _ in range(args.steps):
            model_time[0] = 0.0
            start = time.perf_counter()
            mpc.act(obs, histories, log_factors)
            timings.append((time.perf_counter() - start, model_time[0]))
        planning.predict_next = forward
        elapsed, in_model = min(timings)
        flops = forward_flops(world, n * cem.population * particles) * cem.iterations * cem.horizon
        rate = flops / in_model
        print(f"{n:>5} {n / elapsed:>9.2f} {elapsed:>8.2f} {in_model:>12.2f} "
              f"{rate / 1e9:>8.1f} {rate / peak:>8.0%} {(elapsed - in_model) / elapsed:>8.0%}")


if __name__ == "__main__":
    main()
