"""QPSO's accuracy and cost against its budget (particles x iterations): Odin, random partial faults.

:func:`budget_table` gives one row per (method, particles, iterations): the time per allocation, one call
at a time (``allocate``) and batched (``allocate_many``), and the l-inf gap ||T||_inf - ||T*||_inf to the
exact optimum of ``linf`` over random attainable demands: median, p99 and the share within 1e-3 and 1e-6.
:func:`smallest_budget` picks the cheapest budget reaching a gap on a share of the demands. Times are
wall-clock on a shared machine: compare rows of one run, not runs.

    python -m benchmarks.qpso_budget
"""

from __future__ import annotations

import time
from collections.abc import Sequence

import numpy as np
import pandas as pd

import allocators


def feasible_demands(count: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``count`` random demands in [-0.5, 0.5]^3 with weights in [0.1, 1]^4 that Odin can meet.

    Returns demands (count, 3), weights (count, 4) and the exact optimum ||T*||_inf (count,).
    """
    rng = np.random.default_rng(seed)
    linf = allocators.create("linf")
    demands, weights = np.empty((0, 3)), np.empty((0, 4))
    while len(demands) < count:  # about 30% of the draws are attainable
        tau = rng.uniform(-0.5, 0.5, size=(4 * count, 3))
        w = rng.uniform(0.1, 1.0, size=(4 * count, 4))
        keep = linf.allocate_many(tau, w).feasible
        demands, weights = np.vstack([demands, tau[keep]])[:count], np.vstack([weights, w[keep]])[:count]
    optimum = np.max(np.abs(linf.allocate_many(demands, weights).thrust), axis=1)
    return demands, weights, optimum


def measure(
    method: str,
    particles: int,
    iterations: int,
    demands: np.ndarray,
    weights: np.ndarray,
    optimum: np.ndarray,
    *,
    single_calls: int = 50,
    repeat: int = 3,
    seed: int = 0,
) -> dict[str, object]:
    """One row of :func:`budget_table`; times are the best of ``repeat`` runs (less noise from other load)."""
    allocator = allocators.create(method, particles=particles, iterations=iterations, seed=seed)
    single = batched = np.inf
    for _ in range(repeat):
        start = time.perf_counter()
        for demand, w in zip(demands[:single_calls], weights[:single_calls], strict=True):
            allocator.allocate(demand, w)
        single = min(single, (time.perf_counter() - start) / single_calls)
        start = time.perf_counter()
        batch = allocator.allocate_many(demands, weights)
        batched = min(batched, (time.perf_counter() - start) / len(demands))
    gap = np.max(np.abs(batch.thrust), axis=1) - optimum
    return {
        "method": method,
        "particles": particles,
        "iterations": iterations,
        "budget": particles * iterations,
        "single_ms": 1e3 * single,
        "batch_us": 1e6 * batched,
        "gap_median": float(np.median(gap)),
        "gap_p99": float(np.quantile(gap, 0.99)),
        "within_1e-3": float(np.mean(gap <= 1e-3)),
        "within_1e-6": float(np.mean(gap <= 1e-6)),
    }


def budget_table(
    count: int = 1000,
    *,
    methods: Sequence[str] = ("qpso", "qpso-1d"),
    particles: Sequence[int] = (5, 10, 20, 30),
    iterations: Sequence[int] = (10, 20, 30, 40, 60, 100),
    seed: int = 0,
) -> pd.DataFrame:
    """Every (method, particles, iterations) on the same ``count`` demands, in one run."""
    demands, weights, optimum = feasible_demands(count, seed)
    rows = [
        measure(method, p, i, demands, weights, optimum, seed=seed)
        for method in methods
        for p in particles
        for i in iterations
    ]
    return pd.DataFrame(rows)


def smallest_budget(table: pd.DataFrame, column: str = "within_1e-6", share: float = 0.99) -> pd.DataFrame:
    """Per method, the row with the least particles x iterations whose ``column`` is >= ``share``."""
    good = table[table[column] >= share]
    return good.sort_values(["budget", "single_ms"]).groupby("method", sort=False).head(1)


def main() -> None:
    table = budget_table()
    with pd.option_context("display.width", 160, "display.max_rows", 200):
        print(table.to_string(index=False, float_format=lambda v: f"{v:.3g}"))
        print("\nsmallest budget within 1e-6 on >= 99% of the demands:")
        print(smallest_budget(table).to_string(index=False, float_format=lambda v: f"{v:.3g}"))


if __name__ == "__main__":
    main()
