"""Seeds derived from names, so that every random draw is reproducible and independent.

A stage's generator is seeded from (base seed, stage, env, split, setting, ...): the same
parts always give the same seed, and different parts give unrelated streams.
"""

from __future__ import annotations

import hashlib


def derive_seed(base_seed: int, *parts: object) -> int:
    """A 63-bit seed that depends on `base_seed` and on the string form of every part."""
    digest = hashlib.sha256(repr((int(base_seed),) + tuple(str(p) for p in parts)).encode()).digest()
    return int.from_bytes(digest[:8], "little") >> 1
