r"""This project's planner beside mbrl-lib's, at equal work, timed interleaved in one run.

    python benchmarks/peer_mbrl.py [--threads 1 2] [--rounds 5] [--precision float32 bfloat16] \
        [--planner cem icem]

Both plan one halfcheetah step with the paper's planner (CEM: population 200, horizon 30,
5 iterations, 50 elites, momentum 0.1; 20 particles over an ensemble of 5 Gaussian MLPs
34 -> 4 x 200 SiLU -> 36, fixed member per particle): 150 forward passes of 4,000 rows,
160.8 GFLOP per env step. With `--planner icem` both plan with iCEM at config.yaml's iCEM
options (noise exponent 2.0, population decay 1.25, 30% of the elites kept; mbrl-lib's
`ICEMOptimizer`), the first step of an episode (no elites carried in yet), float32 only.
mbrl-lib gets the 10-dim context as part of its model input (its
`obs_process_fn` appends 10 zeros to the 18-dim observation), so its MLP has our shapes.
mbrl-lib's side is its CEM `TrajectoryOptimizerAgent` over `ModelEnv` and
`OneDTransitionRewardModel`, as its PETS example builds it; it has no bfloat16 path, so a
bfloat16 row compares our bfloat16 planner with its float32 one. Per (threads, precision): the
minimum and median over rounds of seconds per env step, the model's GFLOP/s at the minimum,
and that rate as a fraction of an n x n matmul in the same precision on the same threads.
Both models are untrained: the time does not depend on the weights.

mbrl-lib is not a dependency of this project. Put it in a throwaway venv (mbrl 0.2.0 pins an
old hydra, so those three go in without their dependencies), with this project beside it:

    python3.11 -m venv /tmp/mbrl-venv
    /tmp/mbrl-venv/bin/pip install torch==2.13.0 && /tmp/mbrl-venv/bin/pip install mbrl==0.2.0
    /tmp/mbrl-venv/bin/pip install --no-deps hydra-core==1.3.8 omegaconf==2.3.0 antlr4-python3-runtime==4.9.3
    /tmp/mbrl-venv/bin/pip install --no-deps $(grep -iE \
        -e '^(gymnasium|mujoco[a-z-]*|glfw|PyOpenGL|pandas|scikit-learn|joblib|threadpoolctl)==' \
        -e '^(cloudpickle|Farama-Notifications|typing_extensions|python-dateutil)==' environment.lock)
    /tmp/mbrl-venv/bin/pip install --no-deps --no-build-isolation -e .
    /tmp/mbrl-venv/bin/python benchmarks/peer_mbrl.py
"""

from __future__ import annotations

import argparse
import itertools
import math
import statistics
import sys
import time

import numpy as np
import torch

try:
    import mbrl.models
    import mbrl.planning
    import omegaconf
except ImportError as error:
    sys.exit(f"peer_mbrl: mbrl-lib is not importable here ({error}); see this script's docstring for the "
             f"throwaway venv it runs in")

from planner_throughput import cpu_model, matmul_rate  # beside this script: the same reference and CPU name

from hpm import envs, pipeline, precision
from hpm.config import DEFAULT_CONFIG, load_config
from hpm.methods import Dims
from hpm.planning import icem
from hpm.planning.mpc import MPC, ModelObjectiveFactory
from hpm.world import WorldModel

ENV = "halfcheetah"
PAPER = load_config(DEFAULT_CONFIG)
CEM = pipeline.planner_config(PAPER)  # the paper's: 200 x 30 x 5, 50 elites, alpha 0.1
PLANNERS = {"cem": CEM, "icem": pipeline.planner_config(PAPER, kind="icem")}  # iCEM: config.yaml's options
PARTICLES, CONTEXT_DIM, ENSEMBLE, HIDDEN, LAYERS = 20, 10, 5, 200, 4


def first_step_samples(cem) -> int:
    """Candidate sequences of an episode's first step: iCEM carries no elites into its first iteration."""
    if cem.kind == "cem":
        return cem.population * cem.iterations
    return icem.samples_per_step(cem) - math.ceil(cem.keep_elites * cem.elites)


def model_flops_per_step(obs_dim: int, act_dim: int, cem) -> float:
    sizes = [obs_dim + act_dim + CONTEXT_DIM] + [HIDDEN] * LAYERS + [2 * obs_dim]
    per_row = sum(2 * a * b for a, b in itertools.pairwise(sizes))
    return per_row * first_step_samples(cem) * PARTICLES * cem.horizon


def ours(obs: np.ndarray, obs_dim: int, act_dim: int, dtype: torch.dtype, cem):
    """One env step of this project's planner (a fresh MPC each call: no warm start, like mbrl's first step)."""
    torch.manual_seed(0)
    world = WorldModel(Dims(obs_dim, act_dim, 2, 10), "context", {"context_dim": CONTEXT_DIM},
                       pipeline.dynamics_config(PAPER, hidden=HIDDEN, layers=LAYERS, ensemble_size=ENSEMBLE)).eval()
    factory = ModelObjectiveFactory(world, ENV, PARTICLES, rows_per_pass=4000, dtype=dtype)
    obs_t = torch.as_tensor(obs[None], dtype=torch.float32)
    histories, log_factors = torch.zeros(1, 10, obs_dim + act_dim), torch.zeros(1, 2)

    def step():
        mpc = MPC(factory, cem, act_dim)
        mpc.reset([0])
        return mpc.act(obs_t, histories, log_factors)

    return step


def theirs(env, obs: np.ndarray, obs_dim: int, act_dim: int, cem):
    """One env step of mbrl-lib's CEM agent at the same sizes (float32: it has no other path)."""
    torch.manual_seed(0)
    member = mbrl.models.GaussianMLP(obs_dim + act_dim + CONTEXT_DIM, obs_dim, "cpu", num_layers=LAYERS,
                                     ensemble_size=ENSEMBLE, hid_size=HIDDEN, propagation_method="fixed_model",
                                     learn_logvar_bounds=True,
                                     activation_fn_cfg={"_target_": "torch.nn.SiLU"})
    context = np.zeros(CONTEXT_DIM, dtype=np.float32)
    model = mbrl.models.OneDTransitionRewardModel(
        member, target_is_delta=True, normalize=True, learned_rewards=False,
        obs_process_fn=lambda o: np.concatenate([o, np.broadcast_to(context, o.shape[:-1] + context.shape)], -1)
        if isinstance(o, np.ndarray) else torch.cat([o, o.new_zeros(o.shape[:-1] + (CONTEXT_DIM,))], -1))
    reward = envs.env_class(ENV).planning_reward

    def reward_fn(action, next_obs):  # mbrl's signature: the next state only, which is all ours reads
        return reward(next_obs, action, next_obs)[:, None]

    model_env = mbrl.models.ModelEnv(env, model, lambda a, o: torch.zeros(len(o), 1, dtype=torch.bool), reward_fn,
                                     generator=torch.Generator().manual_seed(0))
    optimizer = {"num_iterations": cem.iterations, "elite_ratio": cem.elites / cem.population,
                 "population_size": cem.population, "alpha": cem.alpha, "lower_bound": "???", "upper_bound": "???",
                 "device": "cpu"}
    if cem.kind == "cem":
        optimizer |= {"_target_": "mbrl.planning.CEMOptimizer", "return_mean_elites": True, "clipped_normal": False}
    else:  # iCEM executes the best sequence seen, as ours does
        optimizer |= {"_target_": "mbrl.planning.ICEMOptimizer", "return_mean_elites": False,
                      "population_decay_factor": cem.population_decay, "colored_noise_exponent": cem.noise_beta,
                      "keep_elite_frac": cem.keep_elites}
    agent_cfg = omegaconf.OmegaConf.create({
        "_target_": "mbrl.planning.TrajectoryOptimizerAgent", "_recursive_": False,
        "action_lb": [-1.0] * act_dim, "action_ub": [1.0] * act_dim, "planning_horizon": cem.horizon,
        "replan_freq": 1, "verbose": False, "optimizer_cfg": optimizer,
    })
    agent = mbrl.planning.create_trajectory_optim_agent_for_model(model_env, agent_cfg, num_particles=PARTICLES)

    def step():
        agent.reset()
        return agent.act(obs)

    return step


def timed(step) -> float:
    start = time.perf_counter()
    step()
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--precision", nargs="+", default=["float32", "bfloat16"], choices=["float32", "bfloat16"])
    parser.add_argument("--matmul-size", type=int, default=2048)
    parser.add_argument("--planner", nargs="+", default=["cem"], choices=list(PLANNERS))
    args = parser.parse_args()
    native = sorted(set(precision.NATIVE_BFLOAT16_FLAGS) & precision.cpu_flags())
    print(f"cpu: {cpu_model()}; bfloat16 flags: {' '.join(native) or 'none (bfloat16 is emulated)'}; "
          f"torch {torch.__version__}; mbrl {mbrl.__version__}")
    env = envs.make(ENV, {p: 1.0 for p in envs.env_class(ENV).parameters})
    obs = env.reset(seed=0)[0].astype(np.float32)
    obs_dim, act_dim = obs.shape[0], env.action_space.shape[0]
    print(", ".join(f"{kind}: {model_flops_per_step(obs_dim, act_dim, PLANNERS[kind]) / 1e9:.1f} GFLOP of model "
                    f"per env step" for kind in args.planner) + f"; {args.rounds} interleaved rounds after a warm-up")
    print(f"{'threads':>7} {'planner':>7} {'precision':>9} {'system':>8} {'min s':>7} {'median s':>8} {'GFLOP/s':>8} "
          f"{'of matmul':>9} {'ours faster':>11}")
    for threads in args.threads:
        torch.set_num_threads(threads)
        references = {name: matmul_rate(args.matmul_size, dtype=getattr(torch, name))
                      for name in dict.fromkeys(["float32", *args.precision])}
        for kind, name in itertools.product(args.planner, args.precision):
            if kind == "icem" and name != "float32":
                continue
            cem, dtype = PLANNERS[kind], getattr(torch, name)
            flops = model_flops_per_step(obs_dim, act_dim, cem)
            systems = {"ours": ours(obs, obs_dim, act_dim, dtype, cem),
                       "mbrl-lib": theirs(env, obs, obs_dim, act_dim, cem)}
            for step in systems.values():
                step()  # warm-up
            times: dict[str, list[float]] = {k: [] for k in systems}
            for _ in range(args.rounds):
                for key, step in systems.items():
                    times[key].append(timed(step))
            for key in systems:
                best, median = min(times[key]), statistics.median(times[key])
                rate = flops / best
                system_precision = name if key == "ours" else "float32"
                ratio = "" if key == "ours" else f"{min(times[key]) / min(times['ours']):.2f}x"
                print(f"{threads:>7} {kind:>7} {system_precision:>9} {key:>8} {best:>7.2f} {median:>8.2f} "
                      f"{rate / 1e9:>8.1f} "
                      f"{rate / references[system_precision]:>8.0%} {ratio:>11}")
        print(f"{'':>7} references, {args.matmul_size}^2 matmul: "
              + ", ".join(f"{name} {rate / 1e9:.1f} GFLOP/s" for name, rate in references.items()))


if __name__ == "__main__":
    main()
