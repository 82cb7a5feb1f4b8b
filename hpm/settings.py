"""Dynamics settings: which scale factors an environment runs with, and their names on disk.

A setting maps an environment's parameter names to scale factors, e.g.
``{"mass": 1.5, "damping": 1.5}``. Its id, ``mass1.5_damping1.5``, names its data files.
"""

from __future__ import annotations

import itertools
import re
from collections.abc import Mapping, Sequence

COMBINE_MODES = ("together", "grid")

_PART = re.compile(r"^([a-z]+)([0-9]+(?:\.[0-9]+)?)$")
# A whole setting id as a Snakemake wildcard constraint: <name><factor> parts joined by "_".
SETTING_ID_PATTERN = r"[a-z]+[0-9.]+(_[a-z]+[0-9.]+)*"


def setting_id(setting: Mapping[str, float]) -> str:
    """Stable file-name form of a setting, parameters in the order given."""
    return "_".join(f"{name}{float(factor):g}" for name, factor in setting.items())


def parse_setting_id(text: str) -> dict[str, float]:
    setting: dict[str, float] = {}
    for part in text.split("_"):
        match = _PART.match(part)
        if match is None:
            raise ValueError(f"malformed setting id {text!r}: part {part!r} is not <name><factor>")
        setting[match.group(1)] = float(match.group(2))
    return setting


def combine_factors(
    parameters: Sequence[str], factors: Sequence[float], combine: str
) -> list[dict[str, float]]:
    """Settings of an env with these parameters from one factor list.

    ``together``: every parameter takes the same factor (one setting per factor).
    ``grid``: every combination of factors across parameters.
    """
    if combine == "together":
        return [{name: float(f) for name in parameters} for f in factors]
    if combine == "grid":
        return [
            dict(zip(parameters, map(float, combo), strict=True))
            for combo in itertools.product(factors, repeat=len(parameters))
        ]
    raise ValueError(f"unknown combine mode {combine!r}; expected one of {COMBINE_MODES}")


# Which factor list each data split draws its settings from: `train` is the data trained on,
# `heldout` fresh episodes of the training settings, never trained on, `test` the unseen settings.
SPLIT_FACTORS = {"train": "train", "heldout": "train", "test": "test"}
# The splits every evaluation output and table reports on (returns, prediction errors, z and
# its clustering): never the data trained on.
EVALUATION_SPLITS = ("heldout", "test")


def settings_of(config: Mapping, parameters: Sequence[str], split: str) -> list[dict[str, float]]:
    """The settings of an env (given its parameter names) in a split, as the config defines them."""
    factors = config["settings"]["factors"][SPLIT_FACTORS[split]]
    return combine_factors(parameters, factors, config["settings"]["combine"])
