"""The QPSO budget benchmark: its table measures what it says, and the cheapest qualifying budget wins."""

from __future__ import annotations

import numpy as np
import pandas as pd

import allocators
from benchmarks.qpso_budget import budget_table, feasible_demands, smallest_budget


def test_feasible_demands_are_attainable_and_carry_the_exact_optimum():
    demands, weights, optimum = feasible_demands(40, seed=1)
    assert demands.shape == (40, 3) and weights.shape == (40, 4)
    assert np.all(optimum <= 1.0)
    exact = allocators.create("linf").allocate_many(demands, weights)
    np.testing.assert_allclose(np.max(np.abs(exact.thrust), axis=1), optimum)


def test_budget_table_has_one_row_per_setting_and_more_iterations_do_not_hurt():
    table = budget_table(40, methods=("qpso",), particles=(10,), iterations=(5, 60))
    assert list(table["budget"]) == [50, 600]
    assert (table["single_ms"] > 0).all() and (table["batch_us"] > 0).all()
    assert table["gap_median"].iloc[1] <= table["gap_median"].iloc[0]
    assert table["within_1e-6"].between(0, 1).all()


def test_smallest_budget_is_the_cheapest_row_reaching_the_share():
    table = pd.DataFrame(
        {
            "method": ["a", "a", "a", "b"],
            "budget": [100, 200, 300, 100],
            "single_ms": [1.0, 2.0, 3.0, 1.0],
            "within_1e-6": [0.5, 0.995, 1.0, 0.9],
        }
    )
    best = smallest_budget(table)
    assert list(best["method"]) == ["a"] and list(best["budget"]) == [200]
