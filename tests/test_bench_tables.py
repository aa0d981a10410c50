"""Tables 1 and 2 next to the paper's published values (the oracles, typed in from the paper)."""

from __future__ import annotations

import pytest

from benchmarks.tables import COMPARISONS, TABLE_1, TABLE_2, compare_table, paper_tables


def test_every_comparison_has_a_thrust_and_an_achieved_row_per_table():
    frame = paper_tables()
    assert len(frame) == 2 * 2 * len(COMPARISONS)
    assert set(frame["quantity"]) == {"T", "tau_R"}
    assert set(frame["table"]) == {"Table 1", "Table 2"}


@pytest.mark.parametrize("allocator", ["truncate", "scale", "linf"])
def test_truncation_scaling_and_linf_match_the_published_columns_to_the_printed_digits(allocator):
    rows = paper_tables().query("allocator == @allocator")
    assert len(rows) == 4
    assert (rows["max_abs_diff"] <= 5e-5).all(), rows[["table", "quantity", "max_abs_diff"]]


def test_the_published_values_are_the_papers():
    assert TABLE_1.columns["QPSO"].thrust == (0.8267, 0.6933, 0.5333, -0.8267)
    assert TABLE_1.columns["scaling"].achieved == (0.3661, 0.3125, 0.2411)
    assert TABLE_2.columns["truncation"].thrust == (-0.0657, 0.4457, 0.2686, -1.0)
    assert TABLE_2.weights == (1.0, 0.75, 0.5, 1.0)


def test_an_allocator_that_cannot_be_built_keeps_its_rows_with_the_reason():
    frame = compare_table(TABLE_1, (("QPSO", "not-registered"),))
    assert len(frame) == 2 and frame["ours"].isna().all() and frame["max_abs_diff"].isna().all()
    assert frame["status"].str.startswith("unavailable: UnknownAllocatorError").all()
    assert frame["paper"].tolist() == [TABLE_1.columns["QPSO"].thrust, TABLE_1.columns["QPSO"].achieved]


def test_the_papers_hybrid_strategy_approaches_the_qpso_column():
    rows = paper_tables().query("allocator == 'hybrid'")
    assert (rows["max_abs_diff"] <= 5e-4).all(), rows[["table", "quantity", "max_abs_diff", "status"]]
