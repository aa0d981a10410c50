"""Independent oracles for the tests: nothing here shares code with the package under test."""

from __future__ import annotations

import numpy as np
from scipy.optimize import linprog


def linprog_linf(effectiveness: np.ndarray, weights: np.ndarray, demand: np.ndarray) -> float:
    """min t s.t. B W T = tau, -t <= T_i <= t, by scipy's HiGHS (dual simplex): t* of Eq. 21 unbounded.

    ``inf`` when no thrust meets tau (tau off the range of B W).
    """
    a = np.asarray(effectiveness, dtype=float) * np.asarray(weights, dtype=float)
    k, m = a.shape
    eye = np.eye(m)
    result = linprog(
        c=np.r_[np.zeros(m), 1.0],
        A_ub=np.block([[eye, -np.ones((m, 1))], [-eye, -np.ones((m, 1))]]),
        b_ub=np.zeros(2 * m),
        A_eq=np.hstack([a, np.zeros((k, 1))]),
        b_eq=demand,
        bounds=[(None, None)] * m + [(0, None)],
        method="highs",
        options={"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10},
    )
    if result.status == 2:  # infeasible
        return float("inf")
    assert result.status == 0, result.message
    return float(result.fun)
