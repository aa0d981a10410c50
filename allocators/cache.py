"""A small LRU of per-weight-pattern data (maps, plans, solvers).

Faults are piecewise constant in time, so a closed loop meets few distinct weight vectors: what depends
only on B W is built once per pattern and looked up by the bytes of the weight vector.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable
from typing import Generic, TypeVar

import numpy as np

Value = TypeVar("Value")


class WeightCache(Generic[Value]):
    """``cache(weights)`` returns ``build(weights)``, computed once per distinct weight vector."""

    def __init__(self, build: Callable[[np.ndarray], Value], size: int = 64) -> None:
        self._build = build
        self._size = size
        self._entries: OrderedDict[bytes, Value] = OrderedDict()

    def __call__(self, weights: np.ndarray) -> Value:
        key = np.ascontiguousarray(weights, dtype=float).tobytes()
        if key in self._entries:
            self._entries.move_to_end(key)
            return self._entries[key]
        value = self._entries[key] = self._build(weights)
        if len(self._entries) > self._size:
            self._entries.popitem(last=False)
        return value
