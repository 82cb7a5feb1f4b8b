"""Where the planner's model evaluations lose FLOP rate: each layer of the paper's model.

    python benchmarks/model_layers.py [--env halfcheetah] [--rows 800] [--threads 2]

The paper's dynamics model (halfcheetah: obs 18, action 6; z 10; ensemble of 5 x (4 x 200
swish); planner.rows_per_pass 4000 = 800 rows per member). Per layer, as a fraction of a
dense float32 2048^2 matmul measured in the same run:
  bmm           the batched matmul alone;
  bmm+SiLU      the matmul, then torch's SiLU in place: the layer with its bias add made free,
                the most that fusing the bias (and nothing else) could give;
  layer         what the model runs with BLAS (EnsembleLinear: bmm + in-place bias, then SiLU in place);
  oneDNN fused  per member, oneDNN's linear with bias and swish fused in its epilogue on
                prepacked weights (torch's internal mkldnn ops): what a fused kernel reaches.
Then the whole forward pass and predict_next (input normalisation, log-variance bounds,
sampling) as the planner calls it. Inputs are on the scale a trained model sees (unit
normal), not large values whose exp() takes the slow path.
"""

from __future__ import annotations

import argparse
import time

import torch
from planner_throughput import matmul_rate

from hpm import envs, pipeline
from hpm.config import DEFAULT_CONFIG, load_config
from hpm.methods import Dims
from hpm.world import WorldModel

CONTEXT_DIM, HISTORY_LENGTH = 10, 10  # the paper's z and history (K) sizes


def seconds_per_call(fn, calls: int = 200, repeats: int = 5) -> float:
    """The fastest of `repeats` averages over `calls` calls, after a warm-up."""
    with torch.no_grad():
        for _ in range(10):
            fn()
        best = float("inf")
        for _ in range(repeats):
            start = time.perf_counter()
            for _ in range(calls):
                fn()
            best = min(best, (time.perf_counter() - start) / calls)
    return best


def fused_layer(weight: torch.Tensor, bias: torch.Tensor, rows: int, activation: str):
    """oneDNN linear + bias (+ swish) per member on prepacked weights, or None without oneDNN."""
    ops = torch.ops.mkldnn
    if not (torch.backends.mkldnn.is_available() and hasattr(ops, "_linear_pointwise")
            and hasattr(ops, "_reorder_linear_weight")):
        return None
    packed = [ops._reorder_linear_weight(weight[e].t().contiguous(), rows) for e in range(len(weight))]
    biases = [bias[e, 0].contiguous() for e in range(len(weight))]
    attr = "swish" if activation == "swish" else "none"
    return lambda xs: [ops._linear_pointwise(x, w, b, attr, [], "") for x, w, b in zip(xs, packed, biases, strict=True)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", default="halfcheetah")
    parser.add_argument("--rows", type=int, default=800, help="rows per ensemble member of one pass")
    parser.add_argument("--threads", type=int, default=torch.get_num_threads())
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    config = pipeline.dynamics_config(load_config(DEFAULT_CONFIG))  # the paper's 4 x 200 swish x 5
    cls = envs.env_class(args.env)
    env = envs.make(args.env, envs.unit_setting(args.env))
    obs_dim, act_dim = env.observation_space.shape[0], env.action_space.shape[0]
    world = WorldModel(Dims(obs_dim, act_dim, len(cls.parameters), HISTORY_LENGTH), "context",
                       {"context_dim": CONTEXT_DIM}, config)
    world.eval()
    dynamics, e, rows = world.dynamics, config.ensemble_size, args.rows
    peak = matmul_rate()
    print(f"env {args.env}, threads {args.threads}, {rows} rows per member x {e} members, "
          f"dense 2048^2 matmul: {peak / 1e9:.1f} GFLOP/s")
    print(f"{'layer':>10} {'bmm':>6} {'bmm+SiLU':>9} {'layer':>6} {'oneDNN fused':>13}")
    layers = dynamics.net.layers
    total_flops, seconds = 0, {"bmm": 0.0, "bmm_silu": 0.0, "layer": 0.0, "fused": 0.0}  # summed over the layers
    for i, layer in enumerate(layers):
        k, n = layer.weight.shape[1:]
        flops = 2 * e * rows * k * n
        total_flops += flops
        x = torch.randn(e, rows, k)
        activation = config.activation if i < len(layers) - 1 else "none"

        def model_layer():
            out = layer(x)
            return torch.nn.functional.silu(out, inplace=True) if activation == "swish" else out

        def bmm_silu():
            out = torch.bmm(x, layer.weight)
            return torch.nn.functional.silu(out, inplace=True) if activation == "swish" else out

        timed = {"bmm": seconds_per_call(lambda: torch.bmm(x, layer.weight)), "bmm_silu": seconds_per_call(bmm_silu),
                 "layer": seconds_per_call(model_layer)}
        fused = fused_layer(layer.weight.detach(), layer.bias.detach(), rows, activation)
        members = list(x)
        if fused:
            timed["fused"] = seconds_per_call(lambda: fused(members))
        for name, t in timed.items():
            seconds[name] += t
        fused_text = f"{flops / timed['fused'] / peak:>13.0%}" if fused else f"{'n/a':>13}"
        print(f"{f'{k}x{n}':>10} {flops / timed['bmm'] / peak:>6.0%} {flops / timed['bmm_silu'] / peak:>9.0%} "
              f"{flops / timed['layer'] / peak:>6.0%} {fused_text}")
    fused_text = f"{total_flops / seconds['fused'] / peak:>13.0%}" if seconds["fused"] else f"{'n/a':>13}"
    print(f"{'all five':>10} {total_flops / seconds['bmm'] / peak:>6.0%} "
          f"{total_flops / seconds['bmm_silu'] / peak:>9.0%} "
          f"{total_flops / seconds['layer'] / peak:>6.0%} {fused_text}")
    # SiLU's own cost, on a hidden layer's output: what no fusion of the bias or the tail removes.
    hidden = torch.randn(e, rows, config.hidden)
    scratch = torch.empty_like(hidden)  # out of place: SiLU in place, repeated, would shrink values to denormals
    silu_seconds = seconds_per_call(lambda: torch.ops.aten.silu.out(hidden, out=scratch), calls=500)
    matmul_seconds = seconds_per_call(lambda: torch.bmm(hidden, layers[1].weight))
    print(f"SiLU on a {config.hidden}-wide layer's output: {silu_seconds / hidden.numel() * 1e9:.2f} ns per element, "
          f"{silu_seconds / matmul_seconds:.0%} of that layer's bmm")
    obs, action, z, noise = (torch.randn(e, rows, d) for d in (obs_dim, act_dim, CONTEXT_DIM, obs_dim))
    inputs = torch.cat([obs, action, z], dim=-1)
    forward_rate = total_flops / seconds_per_call(lambda: dynamics.net(inputs))
    predict_rate = total_flops / seconds_per_call(lambda: dynamics.predict_next(obs, action, z, noise))
    print(f"whole forward pass (the layers in turn): {forward_rate / peak:.0%}; "
          f"predict_next (normalise, forward, bounds, sample): {predict_rate / peak:.0%}")


if __name__ == "__main__":
    main()
