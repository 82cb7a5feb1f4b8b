"""The method table: kind name -> Method class. A new method is one module, an entry here, and
its traits and options in hpm.catalog.KINDS."""

from __future__ import annotations

from typing import Any

from hpm import catalog
from hpm.methods.base import Batch, Dims, Method
from hpm.methods.cadm import CaDM
from hpm.methods.hpm import HPM
from hpm.methods.reference import Oracle, PredictionContext, TrueDynamics, Vanilla
from hpm.methods.ria import RIA
from hpm.methods.tmcl import TMCL

METHOD_KINDS: dict[str, type[Method]] = {
    cls.kind: cls for cls in (Vanilla, Oracle, PredictionContext, TrueDynamics, HPM, RIA, CaDM, TMCL)
}


def build_method(kind: str, dims: Dims, options: dict[str, Any] | None = None, dynamics_config=None) -> Method:
    catalog.method_kind(kind)  # an unknown kind: the error names the known ones
    cls = METHOD_KINDS[kind]
    return cls(dims, options or {}, dynamics_config)


__all__ = ["Batch", "Dims", "METHOD_KINDS", "Method", "build_method"]
