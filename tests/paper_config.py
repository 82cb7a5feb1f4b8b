"""Stage configs for unit tests, from the paper's config.yaml with fields replaced: the
defaults live in config.yaml alone (hpm.specs has none)."""

from hpm import pipeline
from hpm.config import DEFAULT_CONFIG, load_config

PAPER = load_config(DEFAULT_CONFIG)


def planner(**overrides):
    return pipeline.planner_config(PAPER, **overrides)


def dynamics(**overrides):
    return pipeline.dynamics_config(PAPER, **overrides)


def training(env="pendulum", method="vanilla", seed=0, **overrides):
    return pipeline.train_config(PAPER, env, method, seed, **overrides)
