"""benchmarks.speed: the tables it returns (no wall-clock assertions: times are only reported)."""

from __future__ import annotations

import numpy as np

from benchmarks.speed import allocator_speed, batch_speed, odin_demands

WEIGHTS = np.array([1.0, 0.75, 0.5, 1.0])


def test_allocator_speed_measures_linf_and_reports_accuracy_against_it():
    frame = allocator_speed(["linf-cvxpy", "qp"], odin_demands(20, WEIGHTS), WEIGHTS, repeat=1)
    assert list(frame.index) == ["linf", "linf-cvxpy", "qp"]
    assert frame.loc["linf", "ratio_to_linf"] == 1.0
    assert (frame["median_us"] > 0).all() and (frame["p95_us"] >= frame["median_us"]).all()
    assert frame.loc["linf-cvxpy", "max_error"] < 1e-9 and frame.loc["linf-cvxpy", "linf_gap"] < 1e-7
    assert frame.loc["qp", "linf_gap"] > 1e-2  # the 2-norm optimum is not the l-inf one


def test_batch_speed_counts_rows():
    frame = batch_speed(["linf"], odin_demands(1000, WEIGHTS), WEIGHTS, repeat=2)
    assert frame.loc["linf", "rows"] == 1000
    assert frame.loc["linf", "best_per_s"] >= frame.loc["linf", "median_per_s"] > 0
