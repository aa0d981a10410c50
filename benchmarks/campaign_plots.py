"""Campaign figures (matplotlib's Agg canvas, no pyplot), from :mod:`benchmarks.campaign`'s tables.

* :func:`draw_ratio_vs_thrust` / :func:`ratio_vs_thrust`: the no-FA / FA RMS ratio against T_m, one line
  (median over seeds) and band (5-95 %) per conditions and fault knowledge, log scale, with the 5x
  line of the paper's claim as tested in ``tests/test_closedloop.py``.
* :func:`draw_rms_by_allocator` / :func:`rms_by_allocator`: box plots of the RMS position error of the
  final window per allocator and knowledge, one panel per conditions.
"""

from __future__ import annotations

import os
from pathlib import Path

import pandas as pd

try:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
except ImportError as exc:  # matplotlib is the optional 'plots' extra
    raise ImportError(
        "the campaign figures need matplotlib, the optional 'plots' extra: "
        "pip install 'auv-allocation[plots]'"
    ) from exc

from closedloop.plots import plain_ticks

PathLike = str | os.PathLike[str]


def _save(figure: Figure, path: PathLike) -> Path:
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    FigureCanvasAgg(figure).print_png(str(out))
    return out


def draw_ratio_vs_thrust(summary: pd.DataFrame, threshold: float = 5.0) -> Figure:
    """``summary`` is :func:`benchmarks.campaign.summarise_ratios`' table."""
    figure = Figure(figsize=(7.0, 4.2), layout="constrained")
    axes = figure.add_subplot()
    for (conditions, allocator, knowledge), group in summary.groupby(
        ["conditions", "allocator", "fault_knowledge"], sort=True
    ):
        ordered = group.sort_values("max_thrust")
        label = f"{conditions}, {allocator}, faults {knowledge} (n = {int(ordered['n'].max())})"
        (line,) = axes.plot(ordered["max_thrust"], ordered["median"], marker="o", label=label)
        axes.fill_between(
            ordered["max_thrust"], ordered["p5"], ordered["p95"], color=line.get_color(), alpha=0.2
        )
    axes.axhline(threshold, color="0.4", linestyle="--", linewidth=1.0)
    axes.axhline(1.0, color="0.7", linestyle=":", linewidth=1.0)
    axes.set(
        xscale="log",
        yscale="log",
        xlabel="thrust limit T_m [N]",
        ylabel="RMS error without FA / with FA",
        title="No-FA / FA RMS position error, final window (median, 5-95 %)",
    )
    plain_ticks(axes.xaxis)
    plain_ticks(axes.yaxis)
    axes.legend(fontsize="small")
    return figure


def ratio_vs_thrust(summary: pd.DataFrame, path: PathLike) -> Path:
    """:func:`draw_ratio_vs_thrust` as a PNG at ``path``."""
    return _save(draw_ratio_vs_thrust(summary), path)


def draw_rms_by_allocator(results: pd.DataFrame, max_thrust: float | None = None) -> Figure:
    """Box plots of ``rms_position_error`` per (allocator, knowledge), one panel per conditions.

    ``results`` is :func:`benchmarks.campaign.run_campaign`'s table; ``max_thrust`` keeps one T_m (default:
    every T_m pooled).
    """
    chosen = results if max_thrust is None else results[results["max_thrust"] == max_thrust]
    panels = sorted(chosen["conditions"].unique())
    figure = Figure(figsize=(3.6 * max(len(panels), 1), 4.0), layout="constrained")
    shared = None  # one y scale for every panel, so the conditions compare at a glance
    for index, conditions in enumerate(panels):
        axes = figure.add_subplot(1, len(panels), index + 1, sharey=shared)
        shared = shared or axes
        here = chosen[chosen["conditions"] == conditions]
        groups = sorted(here.groupby(["allocator", "fault_knowledge"]), key=lambda item: item[0])
        axes.boxplot(
            [group["rms_position_error"].to_numpy() for _, group in groups],
            tick_labels=[f"{a}\n{k}" for (a, k), _ in groups],
        )
        axes.set(yscale="log", title=conditions, ylabel="RMS position error [m]" if index == 0 else "")
    if shared is not None:
        plain_ticks(shared.yaxis)  # the panels share it
    where = "all T_m" if max_thrust is None else f"T_m = {max_thrust:g} N"
    figure.suptitle(f"RMS position error of the final window, per allocator and fault knowledge ({where})")
    return figure


def rms_by_allocator(results: pd.DataFrame, path: PathLike, max_thrust: float | None = None) -> Path:
    """:func:`draw_rms_by_allocator` as a PNG at ``path``."""
    return _save(draw_rms_by_allocator(results, max_thrust), path)
