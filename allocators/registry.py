"""``create(name, effectiveness=None, **options)`` and ``names()``: one entry point for every allocator.

Like ``qpsolvers.solve_qp(..., solver=...)``, the registry maps a name to a class in its own module and
imports that module only when the allocator is created, so a missing optional backend costs nothing
until it is asked for.
"""

from __future__ import annotations

import importlib
from typing import Any

import numpy as np

from allocators.base import Allocator
from allocators.errors import OptionError, UnknownAllocatorError

#: name -> ("module:Class", default options, one-line description)
REGISTRY: dict[str, tuple[str, dict[str, Any], str]] = {
    "pinv": ("allocators.pseudo_inverse:PseudoInverse", {"base": "pinv"}, "B^+ tau, weights ignored (no FA)"),
    "wpinv": ("allocators.pseudo_inverse:PseudoInverse", {"base": "wpinv"}, "(B W)^+ tau, Eq. 16, truncated"),
    "wpinv-eq17": (
        "allocators.pseudo_inverse:PseudoInverse",
        {"base": "eq17"},
        "Eq. 17 as printed, truncated",
    ),
    "truncate": ("allocators.pseudo_inverse:PseudoInverse", {"saturation": "truncate"}, "T-approximation"),
    "scale": ("allocators.pseudo_inverse:PseudoInverse", {"saturation": "scale"}, "S-approximation"),
    "inverse": (
        "allocators.pseudo_inverse:PseudoInverse",
        {"base": "inverse"},
        "Eq. 13: dead columns deleted, square inverse",
    ),
    "linf": ("allocators.linf:Linf", {}, "exact min-l-inf: closed form / LP, direction-preserving"),
    "direct": ("allocators.direct:DirectAllocation", {}, "Durham's direct allocation (QCAT dir_alloc)"),
    "qpso-1d": ("allocators.qpso_based:Qpso1D", {}, "Eq. 23: QPSO over one free thruster"),
    "qpso": ("allocators.qpso_based:Qpso", {}, "QPSO over the whole null space, any m"),
    "hybrid": ("allocators.qpso_based:Hybrid", {}, "the paper's strategy, Fig. 6"),
    "linf-cvxpy": ("allocators.solvers.cvxpy_:LinfCvxpy", {}, "min-l-inf LP, cvxpy + Clarabel (DPP)"),
    "qp": ("allocators.solvers.qpsolvers_:QpSolvers", {}, "min ||T||^2 + slack, qpsolvers (solver=...)"),
    "qp-osqp": ("allocators.solvers.osqp_:QpOsqp", {}, "the same QP, OSQP kept and warm-started"),
    "casadi": ("allocators.solvers.casadi_:Casadi", {}, "the LP / QP through CasADi, Function built once"),
}


def names() -> list[str]:
    """Every registered allocator name."""
    return list(REGISTRY)


def describe() -> dict[str, str]:
    """name -> one-line description."""
    return {name: entry[2] for name, entry in REGISTRY.items()}


def allocator_class(name: str) -> type[Allocator]:
    """The class behind ``name``; raises :class:`UnknownAllocatorError` listing the valid names."""
    if name not in REGISTRY:
        raise UnknownAllocatorError(f"unknown allocator {name!r}; valid names: {', '.join(REGISTRY)}")
    module_name, class_name = REGISTRY[name][0].split(":")
    return getattr(importlib.import_module(module_name), class_name)


def create(name: str, effectiveness: np.ndarray | None = None, **options: Any) -> Allocator:
    """Build the allocator registered as ``name`` for ``effectiveness`` (``None``: Odin's B, Eq. 12)."""
    cls = allocator_class(name)
    settings = {**REGISTRY[name][1], **options}
    try:
        allocator = cls(effectiveness, **settings)
    except TypeError as exc:
        if "unexpected keyword" in str(exc):
            raise OptionError(f"allocator {name!r} does not take the option(s) given: {exc}") from exc
        raise
    allocator.name = name
    return allocator
