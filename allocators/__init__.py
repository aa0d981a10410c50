"""Thruster control allocation: one interface, every method of the paper, and exact solvers.

>>> import allocators
>>> result = allocators.create("linf").allocate([0.41, 0.35, 0.27], weights=[0.5, 1, 1, 1])
>>> round(float(abs(result.thrust).max()), 6)
0.826667
"""

from allocators.base import Allocation, AllocationBatch, Allocator
from allocators.errors import (
    AllocationInputError,
    EffectivenessError,
    NonFiniteError,
    OptionError,
    ShapeError,
    SolverUnavailableError,
    UnknownAllocatorError,
    WeightError,
)
from allocators.odin import ODIN_EFFECTIVENESS
from allocators.registry import create, describe, names

__all__ = [
    "ODIN_EFFECTIVENESS",
    "Allocation",
    "AllocationBatch",
    "AllocationInputError",
    "Allocator",
    "EffectivenessError",
    "NonFiniteError",
    "OptionError",
    "ShapeError",
    "SolverUnavailableError",
    "UnknownAllocatorError",
    "WeightError",
    "create",
    "describe",
    "names",
]
