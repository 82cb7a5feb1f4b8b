"""Iterative model-based RL: fit on all data, collect MPC episodes in sampled training
settings, append, fit again (docs/upstream.md, "Data collection and the training loop").
Checkpoints every iteration and resumes.

Every random draw of iteration i comes from generators seeded by (seed, env, method, i),
so a run resumed from the checkpoint of iteration i continues exactly as it would have.
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import json
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import torch

from hpm import artifacts, envs, matmul
from hpm.data.episodes import Episodes
from hpm.data.transitions import TransitionSet
from hpm.interaction import make_envs, run_episodes
from hpm.io import atomic_path, cpu_state, load_torch, save_torch
from hpm.methods import Batch, Dims
from hpm.planning.mpc import MPC, ModelObjectiveFactory
from hpm.precision import precision_name
from hpm.seeding import derive_seed
from hpm.specs import TrainConfig
from hpm.world import WorldModel, save_world


class TrainingError(RuntimeError):
    pass


def build_world(config: TrainConfig, obs_dim: int, act_dim: int, num_trajectories: int) -> WorldModel:
    dims = Dims(obs_dim, act_dim, len(envs.parameters(config.env)), config.history_length, num_trajectories)
    torch.manual_seed(derive_seed(config.base_seed, "init", config.env, config.method, config.seed))
    return WorldModel(dims, config.method_kind, config.method_options, config.dynamics)


def make_optimizer(world: WorldModel, config: TrainConfig) -> torch.optim.Optimizer:
    """Adam over every parameter of the world (dynamics model and method). Fused: one kernel
    updates each parameter in one pass instead of about ten elementwise passes per tensor
    (docs/performance.md, "Fitting cost per method"); its updates differ from the per-tensor
    loop's in the last bit only, and are deterministic."""
    return torch.optim.Adam(world.parameters(), lr=config.learning_rate, weight_decay=config.weight_decay,
                            fused=True)


def load_optimizer_state(optimizer: torch.optim.Optimizer, state: dict) -> None:
    """A checkpoint's optimizer state, resumed in the optimizer's own form (make_optimizer's):
    torch's load_state_dict restores the saved implementation options too, so a checkpoint of
    the per-tensor Adam would otherwise go on per tensor."""
    form = [{key: group[key] for key in ("fused", "foreach")} for group in optimizer.param_groups]
    optimizer.load_state_dict(state)
    for group, kept in zip(optimizer.param_groups, form, strict=True):
        group.update(kept)


class SegmentSampler:
    """Minibatches of trajectory segments, drawn independently per ensemble member from all
    the data (no bootstrap resample, docs/methods.md): pick trajectories uniformly, then
    `segments_per_trajectory` segments of `segment_length` steps within each, so that every
    batch holds several z of the same trajectory (the positives of the relational losses)."""

    def __init__(self, data: TransitionSet, config: TrainConfig, ensemble_size: int):
        trajectory = data.trajectory.numpy()
        starts = np.flatnonzero(np.r_[True, trajectory[1:] != trajectory[:-1]])
        lengths = np.diff(np.r_[starts, len(trajectory)])
        self.segment_length = min(config.segment_length, int(lengths.max()))
        usable = lengths >= self.segment_length
        self.starts, self.anchors = starts[usable], lengths[usable] - self.segment_length + 1
        self.per_trajectory = config.segments_per_trajectory
        segments = max(1, min(config.batch_size, len(data)) // self.segment_length)
        self.trajectories_per_batch = max(1, segments // self.per_trajectory)
        self.ensemble_size = ensemble_size
        self.rows_per_member = self.trajectories_per_batch * self.per_trajectory * self.segment_length
        self.steps_per_epoch = max(1, len(data) // self.rows_per_member)

    def sample(self, rng: np.random.Generator) -> torch.Tensor:
        """Step indices (E, S, F) of one minibatch."""
        shape = (self.ensemble_size, self.trajectories_per_batch)
        chosen = rng.integers(len(self.starts), size=shape)
        offsets = (rng.random(shape + (self.per_trajectory,)) * self.anchors[chosen][..., None]).astype(np.int64)
        anchors = (self.starts[chosen][..., None] + offsets).reshape(self.ensemble_size, -1)
        return torch.as_tensor(anchors[..., None] + np.arange(self.segment_length))


def fit(world: WorldModel, optimizer: torch.optim.Optimizer, data: TransitionSet, config: TrainConfig,
        rng: np.random.Generator, iteration: int = 0) -> dict[str, float]:
    """`epochs` x (transitions / batch) steps on segment minibatches; mean losses of the last epoch."""
    world.dynamics.fit_normalizers(data.observations, data.next_observations)
    world.method.prepare_fit(iteration, data)
    histories = world.normalize_history(data.histories)
    sampler = SegmentSampler(data, config, world.dynamics.ensemble_size)
    last: dict[str, list[float]] = {}
    for epoch in range(config.epochs):
        last = {}
        for _ in range(sampler.steps_per_epoch):
            index = sampler.sample(rng).to(data.observations.device)
            first = index[..., 0]
            batch = Batch(data.observations[index], data.actions[index], data.next_observations[index],
                          histories[first], data.log_factors[first], data.trajectory[first])
            losses = world.method.loss(world.dynamics, batch)
            if not torch.isfinite(losses["total"]):
                raise TrainingError(f"{config.env}/{config.method}/seed{config.seed}: loss diverged "
                                    f"({ {k: float(v.detach()) for k, v in losses.items()} }) in epoch {epoch}")
            optimizer.zero_grad()
            losses["total"].backward()
            optimizer.step()
            for k, v in losses.items():
                last.setdefault(k, []).append(float(v.detach()))
    return {f"loss_{k}": float(np.mean(v)) for k, v in last.items()}


def mpc_episodes(config: TrainConfig, iteration: int) -> tuple[list[dict[str, float]], list[int]]:
    """The training settings and reset seeds of an iteration's MPC episodes (iteration >= 1),
    drawn from the run's names: a peer or a diagnostic can replay the same initial states."""
    rng = np.random.default_rng(derive_seed(config.base_seed, "train-collect", config.env, config.method,
                                            config.seed, iteration))
    chosen = rng.integers(len(config.train_settings), size=config.episodes_per_iteration)
    settings = [config.train_settings[i] for i in chosen]
    return settings, [int(s) for s in rng.integers(2**31, size=len(settings))]


def checkpoint_key(config: TrainConfig, initial_data: Sequence[Episodes]) -> str:
    """What a checkpoint must match to be resumed: the config's fingerprint and a digest of the
    initial data (a config change that only changes the data, e.g. collect's episodes per
    setting, leaves the train config as it was)."""
    digest = hashlib.sha256()
    for episodes in initial_data:
        for array in (episodes.observations, episodes.actions, episodes.rewards, episodes.next_observations):
            digest.update(np.ascontiguousarray(array).tobytes())
    return f"{config.fingerprint()}-{digest.hexdigest()[:16]}"


def _episodes_to_state(episodes: Sequence[Episodes]) -> list[dict[str, Any]]:
    return [dataclasses.asdict(e) for e in episodes]


def train(config: TrainConfig, initial_data: Sequence[Episodes], run_dir: str | Path, threads: int = 1,
          device: torch.device | str = "cpu", planner_dtype: torch.dtype = torch.float32) -> WorldModel:
    """Train one (env, method, seed) on `device`; writes run_dir/model.pt and run_dir/log.csv.

    The device and the planner's number format (`planner_dtype`, for the MPC episodes it
    collects; fitting is always float32) are not part of the config's fingerprint: a run
    checkpointed on a GPU may resume on a CPU (docs/reliability.md), but not in another planner
    format (its MPC data would mix the two). log.csv records the format, and
    the kernel of the CPU's float32 matmuls (hpm.matmul)."""
    torch.set_num_threads(threads)
    device = torch.device(device)
    run_dir = Path(run_dir)
    checkpoint_path = run_dir / artifacts.CHECKPOINT_FILE
    obs_dim, act_dim = initial_data[0].observations.shape[1], initial_data[0].actions.shape[1]
    trajectories = sum(e.num_episodes for e in initial_data) + (config.iterations - 1) * config.episodes_per_iteration
    world = build_world(config, obs_dim, act_dim, trajectories).to(device)
    optimizer = make_optimizer(world, config)
    collected: list[Episodes] = []
    log_rows: list[dict[str, Any]] = []
    start_iteration = 0
    resume_key = checkpoint_key(config, initial_data)
    if checkpoint_path.exists():
        try:
            state = load_torch(checkpoint_path)
        except Exception as error:  # a checkpoint is written atomically: unreadable means damaged
            raise TrainingError(f"checkpoint {checkpoint_path} is unreadable ({error}); "
                                f"delete it to start this run afresh") from error
        if state["fingerprint"] != resume_key:
            raise TrainingError(f"checkpoint {checkpoint_path} was written by another config or for other initial "
                                f"data ({state['fingerprint']} != {resume_key}); move it away to start afresh")
        saved_precision = state.get("planner_precision", precision_name(planner_dtype))
        if saved_precision != precision_name(planner_dtype):  # the MPC data of one run in one format
            raise TrainingError(f"checkpoint {checkpoint_path} collected its MPC episodes with the planner in "
                                f"{saved_precision}, this job plans in {precision_name(planner_dtype)} "
                                f"(config key 'precision'); move it away to start afresh, or resume in "
                                f"{saved_precision}")
        world.load_state_dict(state["world"])
        load_optimizer_state(optimizer, state["optimizer"])
        collected = [Episodes(**e) for e in state["collected"]]
        log_rows = state["log"]
        start_iteration = state["iteration"] + 1
        print(f"resuming from iteration {start_iteration} ({checkpoint_path})")
    for iteration in range(start_iteration, config.iterations):
        started = time.perf_counter()
        train_return = np.nan
        if iteration > 0:  # iteration 0's data is the collect stage's random episodes
            settings, seeds = mpc_episodes(config, iteration)
            policy = MPC(ModelObjectiveFactory(world, config.env, config.particles, config.rows_per_pass,
                                                 planner_dtype), config.planner, act_dim, device)
            new = run_episodes(make_envs(config.env, settings, config.episode_length), policy, seeds,
                               config.history_length, split="train-mpc")
            collected.extend(new)
            train_return = float(np.mean([e.rewards.sum() for e in new]))
        data = TransitionSet.from_episodes(list(initial_data) + collected, config.history_length).to(device)
        fit_rng = np.random.default_rng(derive_seed(config.base_seed, "fit", config.env, config.method,
                                                    config.seed, iteration))
        losses = fit(world, optimizer, data, config, fit_rng, iteration)
        log_rows.append({"iteration": iteration, "transitions": len(data), "train_return": train_return, **losses,
                         "planner_precision": precision_name(planner_dtype) if iteration > 0 else "",
                         "matmul": matmul.backend() if device.type == "cpu" else device.type,
                         "wall_time_s": time.perf_counter() - started})
        print(json.dumps(log_rows[-1]))
        save_torch({"fingerprint": resume_key, "planner_precision": precision_name(planner_dtype),
                    "iteration": iteration, "world": cpu_state(world.state_dict()),
                    "optimizer": optimizer.state_dict(), "collected": _episodes_to_state(collected), "log": log_rows},
                   checkpoint_path)
    save_world(world, config, run_dir / artifacts.MODEL_FILE)
    with atomic_path(run_dir / artifacts.TRAINING_LOG_FILE) as tmp:
        pd.DataFrame(log_rows).to_csv(tmp, index=False)
    # The checkpoint is for a run cut off before its end; kept past it, a rerun of the finished job
    # (`--forcerun train`, a code change, another HPM_MATMUL) would resume at its last iteration and
    # write the old model again instead of training anew.
    checkpoint_path.unlink(missing_ok=True)
    with contextlib.suppress(OSError):
        checkpoint_path.parent.rmdir()
    return world
