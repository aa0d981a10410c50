"""Tables 1 and 2 of the paper (Sec. 4.3) are the oracles: every printed column, to 4 decimals."""

from __future__ import annotations

import numpy as np
import pytest

import allocators

TABLE_1 = {  # W = diag(1/2 1 1 1), tau = [0.41 0.35 0.27]
    "demand": [0.41, 0.35, 0.27],
    "weights": [0.5, 1, 1, 1],
    "raw": [0.24, 0.4, 0.24, -1.12],  # Sec. 4.3.1 text: the unfeasible weighted pseudo-inverse
    "truncate": ([0.24, 0.4, 0.24, -1.0], [0.38, 0.32, 0.24]),
    "scale": ([0.2143, 0.3571, 0.2143, -1.0], [0.3661, 0.3125, 0.2411]),
    "qpso": ([0.8267, 0.6933, 0.5333, -0.8267], [0.41, 0.35, 0.27]),
    "linf_norm": 0.826667,
}
TABLE_2 = {  # W = diag(1 3/4 1/2 1), tau = [0.4 0.3 0.2]
    "demand": [0.4, 0.3, 0.2],
    "weights": [1, 0.75, 0.5, 1],
    "raw": [-0.0657, 0.4457, 0.2686, -1.0657],
    "truncate": ([-0.0657, 0.4457, 0.2686, -1.0], [0.3836, 0.2836, 0.1836]),
    "scale": ([-0.0617, 0.4182, 0.2520, -1.0], [0.3753, 0.2815, 0.1877]),
    "qpso": ([0.2, 0.8, 0.8, -0.8], [0.4, 0.3, 0.2]),
    "linf_norm": 0.8,
}
TABLES = pytest.mark.parametrize("table", [TABLE_1, TABLE_2], ids=["table1", "table2"])


@TABLES
def test_weighted_pseudo_inverse_before_saturation_matches_text(table):
    raw = allocators.create("wpinv").raw_thrust(table["demand"], table["weights"])
    np.testing.assert_allclose(raw, table["raw"], atol=5e-5)


@TABLES
@pytest.mark.parametrize("column", ["truncate", "scale"])
def test_approximation_columns_match_to_4_decimals(table, column):
    result = allocators.create(column).allocate(table["demand"], table["weights"])
    thrust, achieved = table[column]
    np.testing.assert_allclose(result.thrust, thrust, atol=5e-5)
    np.testing.assert_allclose(result.achieved, achieved, atol=5e-5)
    assert not result.feasible
    assert result.status == {"truncate": "truncated", "scale": "scaled"}[column]


@TABLES
def test_wpinv_is_the_truncation_column(table):
    result = allocators.create("wpinv").allocate(table["demand"], table["weights"])
    np.testing.assert_allclose(result.thrust, table["truncate"][0], atol=5e-5)


@TABLES
def test_linf_reproduces_qpso_column_exactly(table):
    result = allocators.create("linf").allocate(table["demand"], table["weights"])
    thrust, achieved = table["qpso"]
    np.testing.assert_allclose(result.thrust, thrust, atol=5e-5)
    np.testing.assert_allclose(result.achieved, achieved, atol=1e-12)
    assert np.max(np.abs(result.thrust)) == pytest.approx(table["linf_norm"], abs=1e-6)
    assert result.feasible and result.status == "optimal"


def test_eq17_as_printed_solves_b_t_not_b_w_t():
    """Eq. 17 minimises sum w_i T_i^2 subject to B T = tau, so B W T != tau: it cannot give Table 1.

    Table 1 would read [0.24 0.52 0.36 -1.0] (docs/paper-errata.md), and its achieved B W T is not the demand.
    """
    allocator = allocators.create("wpinv-eq17")
    raw = allocator.raw_thrust(TABLE_1["demand"], TABLE_1["weights"])
    np.testing.assert_allclose(raw, [0.24, 0.52, 0.36, -1.0], atol=1e-12)
    np.testing.assert_allclose(allocators.ODIN_EFFECTIVENESS @ raw, TABLE_1["demand"], atol=1e-12)
    result = allocator.allocate(TABLE_1["demand"], TABLE_1["weights"])
    assert not result.feasible
    assert np.max(np.abs(result.achieved - TABLE_1["demand"])) > 0.01
