"""The method table: kind name -> Method class. A new method is one module plus an entry here."""

from __future__ import annotations

from typing import Any

from hpm.methods.base import Batch, Dims, Method
from hpm.methods.reference import Oracle, PredictionContext, TrueDynamics, Vanilla

METHOD_KINDS: dict[str, type[Method]] = {cls.kind: cls for cls in (Vanilla, Oracle, PredictionContext, TrueDynamics)}


def build_method(kind: str, dims: Dims, options: dict[str, Any] | None = None) -> Method:
    try:
        cls = METHOD_KINDS[kind]
    except KeyError:
        raise ValueError(f"unknown method kind {kind!r}; known kinds: {', '.join(METHOD_KINDS)}") from None
    return cls(dims, options or {})


__all__ = ["Batch", "Dims", "METHOD_KINDS", "Method", "build_method"]
