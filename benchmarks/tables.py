"""Tables 1 and 2 of the paper (Sec. 4.3) next to what our allocators compute for the same input.

The published numbers are typed in from the paper and are the oracles; nothing here is derived from our
own output. Each paper column is compared with the allocator that implements it: truncation
(T-approximation) with ``truncate``, scaling (S-approximation) with ``scale``, QPSO with ``hybrid`` (the
paper's Fig. 6 strategy) and with ``linf``, the exact minimum-l-infinity solution the QPSO column
approximates. The paper prints T to 4 decimals (Table 1's truncation column to 2), so a faithful
implementation differs from it by at most 5e-5.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

import allocators
from benchmarks.markdown import cell_text, fixed, markdown_table


@dataclass(frozen=True)
class PublishedColumn:
    """One column of a table: the thrust T and the achieved tau_R = B W T (Eq. 16) as printed."""

    thrust: tuple[float, ...]
    achieved: tuple[float, ...]


@dataclass(frozen=True)
class PublishedTable:
    """A table of Sec. 4.3: its demand tau, weights W and the printed columns by name."""

    name: str
    demand: tuple[float, ...]
    weights: tuple[float, ...]
    columns: dict[str, PublishedColumn]


TABLE_1 = PublishedTable(  # Sec. 4.3.1, one thruster fault
    name="Table 1",
    demand=(0.41, 0.35, 0.27),
    weights=(0.5, 1.0, 1.0, 1.0),
    columns={
        "truncation": PublishedColumn((0.24, 0.4, 0.24, -1.0), (0.38, 0.32, 0.24)),
        "scaling": PublishedColumn((0.2143, 0.3571, 0.2143, -1.0), (0.3661, 0.3125, 0.2411)),
        "QPSO": PublishedColumn((0.8267, 0.6933, 0.5333, -0.8267), (0.41, 0.35, 0.27)),
    },
)
TABLE_2 = PublishedTable(  # Sec. 4.3.2, two thruster faults
    name="Table 2",
    demand=(0.4, 0.3, 0.2),
    weights=(1.0, 0.75, 0.5, 1.0),
    columns={
        "truncation": PublishedColumn((-0.0657, 0.4457, 0.2686, -1.0), (0.3836, 0.2836, 0.1836)),
        "scaling": PublishedColumn((-0.0617, 0.4182, 0.2520, -1.0), (0.3753, 0.2815, 0.1877)),
        "QPSO": PublishedColumn((0.2, 0.8, 0.8, -0.8), (0.4, 0.3, 0.2)),
    },
)
PUBLISHED: tuple[PublishedTable, ...] = (TABLE_1, TABLE_2)

#: (paper column, our allocator) pairs compared in every table.
COMPARISONS: tuple[tuple[str, str], ...] = (
    ("truncation", "truncate"),
    ("scaling", "scale"),
    ("QPSO", "hybrid"),
    ("QPSO", "linf"),
)


def compare_table(
    table: PublishedTable, comparisons: tuple[tuple[str, str], ...] = COMPARISONS
) -> pd.DataFrame:
    """One row per (paper column, allocator, quantity T or tau_R): the paper's vector, ours, max |diff|.

    An allocator that cannot be built (e.g. its optional backend is missing) keeps its rows, with
    ``ours`` empty and the reason in ``status``.
    """
    rows = []
    for column, name in comparisons:
        published = table.columns[column]
        try:
            allocation = allocators.create(name).allocate(table.demand, table.weights)
        except (ImportError, allocators.AllocationInputError) as exc:
            computed: dict[str, tuple[float, ...] | None] = {"T": None, "tau_R": None}
            status = f"unavailable: {type(exc).__name__}: {exc}"
        else:
            computed = {"T": tuple(allocation.thrust), "tau_R": tuple(allocation.achieved)}
            status = allocation.status
        for quantity, paper in (("T", published.thrust), ("tau_R", published.achieved)):
            ours = computed[quantity]
            difference = np.nan if ours is None else float(np.max(np.abs(np.subtract(ours, paper))))
            rows.append(
                {
                    "table": table.name,
                    "paper_column": column,
                    "allocator": name,
                    "quantity": quantity,
                    "paper": paper,
                    "ours": ours,
                    "max_abs_diff": difference,
                    "status": status,
                }
            )
    return pd.DataFrame(rows)


def paper_tables(comparisons: tuple[tuple[str, str], ...] = COMPARISONS) -> pd.DataFrame:
    """Tables 1 and 2 stacked, in the layout of :func:`compare_table`."""
    return pd.concat([compare_table(table, comparisons) for table in PUBLISHED], ignore_index=True)


def paper_tables_markdown(frame: pd.DataFrame) -> str:
    """:func:`paper_tables`' rows as markdown, one table per paper table under its tau and W."""
    sections = []
    for table in PUBLISHED:
        rows = frame[frame["table"] == table.name].drop(columns="table")
        weights = " ".join(f"{w:g}" for w in table.weights)
        heading = f"{table.name}: tau = {cell_text(table.demand)}, W = diag({weights})"
        sections.append(f"{heading}\n\n{markdown_table(rows, formats={'paper': fixed, 'ours': fixed})}\n")
    return "\n".join(sections)
