"""Benchmark figures: what they draw (series, legend labels, styles) and the files plot_all writes."""

from __future__ import annotations

import pytest
from matplotlib.colors import to_rgba

import allocators
from benchmarks import plots, runner
from benchmarks.cases import build_cases
from benchmarks.paper import TABLE_1
from benchmarks.styles import FAMILIES, FAMILY_COLOURS, STYLES, by_family, family_of, style
from closedloop.plots import plain_number

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def results():
    cases = build_cases(random_faults=0, random_demands=2, boundary=2, grid_points=2).select(
        ["odin/table-1/*"]
    )
    return runner.run(cases, ["linf", "truncate", "not-registered"], jobs=1, progress=False).results


def _legend(axes) -> list[str]:
    return [text.get_text() for text in axes.get_legend().get_texts()]


def _series(figure) -> dict[str, object]:
    """label -> scatter collection, over every panel."""
    return {c.get_label(): c for axes in figure.axes for c in axes.collections}


def test_error_vs_runtime_draws_one_panel_per_family_each_allocator_with_every_case(results):
    figure = plots.draw_error_vs_runtime(results)
    panels = [axes for axes in figure.axes if axes.get_visible()]
    assert [axes.get_title() for axes in panels] == ["pseudo-inverse", "exact"]  # FAMILIES' order
    assert [_legend(axes) for axes in panels] == [["truncate"], ["linf"]]  # not-registered raised: not drawn
    per_allocator = results[results["error"] == ""].groupby("allocator").size()
    series = _series(figure)
    assert {name: len(series[name].get_offsets()) for name in ("linf", "truncate")} == per_allocator.loc[
        ["linf", "truncate"]
    ].to_dict()
    assert "µs" in panels[-1].get_xlabel()


def test_family_panels_share_their_scales(results):
    figure = plots.draw_error_vs_runtime(results)
    first, second = (axes for axes in figure.axes if axes.get_visible())
    assert first.get_xlim() == second.get_xlim() and first.get_ylim() == second.get_ylim()
    slice_panels = plots.draw_attainable_slice(["linf", "scale"], weights=(0, 1, 1, 1), demands=6).axes
    assert slice_panels[0].get_xlim() == slice_panels[1].get_xlim()
    assert slice_panels[0].get_ylim() == slice_panels[1].get_ylim()


def test_exact_allocators_are_filled_and_approximate_ones_hollow(results):
    series = _series(plots.draw_error_vs_runtime(results))
    linf, truncate = series["linf"], series["truncate"]
    assert linf.get_facecolors()[0][3] > 0 and to_rgba(STYLES["linf"].colour)[:3] == tuple(
        linf.get_facecolors()[0][:3]
    )
    assert truncate.get_facecolors().size == 0 or truncate.get_facecolors()[0][3] == 0


def test_the_attainable_slice_leaves_out_allocators_that_cannot_be_built():
    figure = plots.draw_attainable_slice(["linf", "not-registered", "scale"], weights=(0, 1, 1, 1), demands=6)
    pseudo, exact = figure.axes
    assert (pseudo.get_title(), exact.get_title()) == ("pseudo-inverse", "exact")
    boundary = ["attainable boundary (t* = 1)", "demand (1.2x beyond)"]
    assert _legend(pseudo) == [*boundary, "scale"] and _legend(exact) == [*boundary, "linf"]
    for axes in (pseudo, exact):  # the demands, then the family's one allocator
        assert [len(series.get_offsets()) for series in axes.collections[-2:]] == [6, 6]


def test_runtime_boxes_are_cpu_time_so_waits_for_a_core_do_not_move_them(results):
    loaded = results.copy()
    linf = (loaded["allocator"] == "linf") & (loaded["error"] == "")
    loaded.loc[linf, ["solve_time", "wall_time"]] = 1.0  # every call waited a second for a core
    (axes,) = plots.draw_runtime(loaded).axes
    assert "CPU time" in axes.get_ylabel() and "CPU time" in axes.get_title()
    medians = {
        name: 1e6 * loaded.loc[loaded["allocator"] == name, "cpu_time"].median()
        for name in ("truncate", "linf")
    }
    drawn = [line.get_ydata()[0] for line in axes.lines if line.get_color() == "white"]
    assert drawn == pytest.approx([medians["truncate"], medians["linf"]], rel=1e-12)
    assert axes.get_ylim()[1] < 1e5  # µs: the waits are not in the CPU time


def test_runtime_boxes_are_coloured_by_family_and_rare_slow_calls_do_not_set_the_scale(results):
    loaded = results.copy()
    slow = loaded.index[(loaded["allocator"] == "linf") & (loaded["error"] == "")][0]
    loaded.loc[slow, "cpu_time"] = 1.0  # one call that took a second of CPU
    (axes,) = plots.draw_runtime(loaded).axes
    assert axes.get_ylim()[1] < 1e5  # µs: the 1e6 µs outlier is beyond the 95 % whisker, not drawn
    labels = [tick.get_text() for tick in axes.get_xticklabels()]
    assert labels == ["truncate", "linf"]  # grouped by family, pseudo-inverses first
    colours = [patch.get_facecolor()[:3] for patch in axes.patches]
    assert colours == [to_rgba(FAMILY_COLOURS[family])[:3] for family in ("pseudo-inverse", "exact")]
    assert _legend(axes) == ["pseudo-inverse", "exact"]


def test_log_axes_have_plain_tick_labels(results):
    (axes,) = plots.draw_runtime(results).axes
    formatter = axes.yaxis.get_major_formatter()
    assert [formatter(x) for x in (0.01, 1.0, 10.0, 1000.0, 100000.0)] == [
        "0.01",
        "1",
        "10",
        "1,000",
        "100,000",
    ]
    assert [plain_number(x) for x in (0.5, 2.0, 0.0, -3.0, 1e-7, 0.1 + 0.2)] == [
        "0.5",
        "2",
        "0",
        "-3",
        "0.0000001",
        "0.3",
    ]


def test_every_registered_allocator_has_its_own_style_and_a_family():
    assert set(allocators.names()) <= set(STYLES)
    drawn = {(s.colour, s.marker, s.exact) for s in map(style, allocators.names())}
    assert len(drawn) == len(allocators.names())
    for family in FAMILIES:  # a family shares a panel: its members' colours alone tell them apart
        colours = [s.colour for s in STYLES.values() if s.family == family]
        assert colours and len(set(colours)) == len(colours), family
    assert {s.family for s in STYLES.values()} == set(FAMILIES)
    assert style("unregistered").colour == "0.5" and family_of("unregistered") == "other"
    assert list(by_family(["linf", "unregistered", "pinv", "px4"])) == [
        "pseudo-inverse",
        "exact",
        "firmware mixer",
        "other",
    ]


def test_plot_all_writes_three_pngs_and_returns_their_paths(results, tmp_path):
    paths = plots.plot_all(results, tmp_path / "figures", slice_weights=TABLE_1.weights)
    assert [p.name for p in paths] == ["runtime.png", "error_vs_runtime.png", "attainable_slice.png"]
    for path in paths:
        assert path.read_bytes()[:8] == PNG


def test_campaign_panels_share_one_scale_and_ratios_have_plain_ticks():
    import numpy as np
    import pandas as pd

    from benchmarks import campaign_plots

    rows = [
        {
            "conditions": c,
            "allocator": a,
            "fault_knowledge": "true",
            "max_thrust": 80.0,
            "rms_position_error": e,
        }
        for c, scale in (("ideal", 1e-4), ("lab-tank", 1e-1))
        for a in ("linf", "pinv")
        for e in scale * np.array([1.0, 2.0, 3.0])
    ]
    panels = campaign_plots.draw_rms_by_allocator(pd.DataFrame(rows)).axes
    assert len(panels) == 2 and panels[0].get_ylim() == panels[1].get_ylim()
    assert panels[0].get_ylim()[0] < 1e-4 and panels[0].get_ylim()[1] > 0.3  # both panels' data on it
    summary = pd.DataFrame(
        {
            "conditions": "ideal",
            "allocator": "linf",
            "fault_knowledge": "true",
            "max_thrust": [20.0, 40.0, 80.0],
            "median": [2.0, 3.0, 4.0],
            "p5": [1.5, 2.5, 3.5],
            "p95": [2.5, 3.5, 6.0],
            "n": 3,
        }
    )
    (axes,) = campaign_plots.draw_ratio_vs_thrust(summary).axes
    figure = axes.get_figure()
    figure.canvas.draw()
    labels = [t.get_text() for t in axes.get_yticklabels() if t.get_text()]
    assert labels and all(
        "10^" not in label and "times" not in label and "$" not in label for label in labels
    )
    assert "2" in labels and "5" in labels  # a short log axis is still labelled, in plain numbers
