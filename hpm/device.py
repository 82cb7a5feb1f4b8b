"""Where the model jobs compute: the config's `device` (auto, cpu or cuda) as a torch device."""

from __future__ import annotations

import torch

DEVICE_CHOICES = ("auto", "cpu", "cuda")


def resolve_device(name: str) -> torch.device:
    """`auto` is CUDA when torch sees a GPU, else the CPU; `cuda` without a GPU is an error."""
    if name not in DEVICE_CHOICES:
        raise ValueError(f"config key 'device': {name!r} is not one of {', '.join(DEVICE_CHOICES)}")
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    if name == "cuda" and not torch.cuda.is_available():
        raise ValueError("config key 'device': 'cuda' asked for, but torch sees no CUDA device "
                         "(use 'auto' to fall back to the CPU)")
    return torch.device(name)
