"""The methods: kind name -> Method class. A new method is one module in this package (a Method
subclass with a `kind`), its traits and options in hpm.catalog.KINDS, and a config entry; the
class registers itself by its kind when the module below imports it."""

from __future__ import annotations

import importlib
import pkgutil
from typing import Any

from hpm import catalog
from hpm.methods.base import METHOD_CLASSES, Batch, Dims, Method
from hpm.specs import DynamicsConfig

for _module in pkgutil.iter_modules(__path__):
    importlib.import_module(f"{__name__}.{_module.name}")


def build_method(kind: str, dims: Dims, options: dict[str, Any] | None = None,
                 dynamics_config: DynamicsConfig | None = None) -> Method:
    """The method of `kind`; `dynamics_config`, the forward model's, for a kind that copies it."""
    declared = catalog.method_kind(kind)  # an unknown kind: the error names the known ones
    if not declared.learns_model:
        raise ValueError(f"method kind {kind!r} plans in the {declared.planner} and has no learned model")
    try:
        cls = METHOD_CLASSES[kind]
    except KeyError:
        raise ValueError(f"method kind {kind!r} is in hpm.catalog but no module of hpm.methods declares it") from None
    if not cls.builds_like_dynamics:
        return cls(dims, options or {})
    if dynamics_config is None:
        raise ValueError(f"{kind} builds a model like the forward dynamics model: give its dynamics_config")
    return cls(dims, options or {}, dynamics_config)


__all__ = ["METHOD_CLASSES", "Batch", "Dims", "Method", "build_method"]
