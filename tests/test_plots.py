"""The Sec. 5 figures: written as PNG from simulate() frames, and what they draw."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from closedloop import simulate
from closedloop.plots import (
    TRACK_MARGIN,
    draw_comparison,
    draw_errors,
    draw_thrusts,
    draw_tracking,
    fault_changes,
    paper_figures,
)

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def short_runs():
    fa, nofa = (
        simulate("circle", allocator="linf", duration=1.0),
        simulate("circle", allocator="pinv", fault_knowledge="none", duration=1.0),
    )
    sinus = simulate("sinusoid", allocator="linf", duration=1.0)
    controllers = {
        c: simulate("comparison", allocator="linf", controller=c, duration=1.0)
        for c in ("cascaded", "adaptive")
    }
    return {"with FA": fa, "without FA": nofa}, {"with FA": sinus}, controllers


def test_paper_figures_writes_figs_9_to_15_as_png(tmp_path, short_runs):
    written = paper_figures(*short_runs, tmp_path / "figures")
    assert [p.name[:5] for p in written] == [f"fig{n:02d}" for n in range(9, 16)]
    for path in written:
        assert path.read_bytes()[:8] == PNG_SIGNATURE


# -- what the figures draw, on small frames built here -------------------------------------------------


def _frame(steps: int = 41, dt: float = 0.5, change_at: float = 10.0) -> pd.DataFrame:
    """A 20 s run whose thruster 1 is dead until ``change_at``, then W = diag(1 0.75 0.5 1)."""
    t = np.arange(steps) * dt
    angle = t / 5.0
    frame = pd.DataFrame({"t": t, "x_d": np.cos(angle), "y_d": np.sin(angle)})
    frame["x"], frame["y"] = frame["x_d"] + 0.1, frame["y_d"]
    frame["e_x"], frame["e_y"] = 0.1, 0.0
    frame["e_psi"] = -0.1  # simulate() wraps it (controllers.base.wrap_angle, the one angle wrap)
    frame["e_pos"] = 0.1
    for i, (before, after) in enumerate(zip((0, 1, 1, 1), (1, 0.75, 0.5, 1), strict=True), start=1):
        frame[f"thrust_{i}"] = 0.5
        frame[f"weight_{i}"] = np.where(t < change_at, before, after)
    return frame


def _vertical_lines(axes) -> list[float]:
    return [line.get_xdata()[0] for line in axes.lines if len(set(line.get_xdata())) == 1]


def test_every_fault_phase_is_marked_and_labelled_the_first_one_too():
    run = _frame()
    assert fault_changes(run) == [(10.0, (1.0, 0.75, 0.5, 1.0))]
    for figure in (draw_errors({"with FA": run}), draw_thrusts({"with FA": run})):
        assert all(_vertical_lines(axes) == [10.0] for axes in figure.axes)
        notes = [(text.xy[0], text.get_text()) for text in figure.axes[0].texts]
        assert notes == [(0.0, "W = diag(0 1 1 1)"), (10.0, "W = diag(1 0.75 0.5 1)")]
        assert not any(axes.texts for axes in figure.axes[1:])  # labelled once, on the top panel


def test_heading_errors_are_drawn_as_the_run_wrapped_them():
    figure = draw_errors({"run": _frame()})
    heading = figure.axes[2].lines[0].get_ydata()
    np.testing.assert_allclose(heading, -0.1)
    run = simulate("circle", allocator="linf", duration=1.0)
    assert run["e_psi"].between(-np.pi, np.pi, inclusive="left").all()


def test_thrusts_are_labelled_commanded_and_delivered_is_drawn_when_present():
    plain, delivering = _frame(), _frame()
    for i in range(1, 5):
        delivering[f"delivered_{i}"] = delivering[f"thrust_{i}"] * delivering[f"weight_{i}"]
    figure = draw_thrusts({"a": plain, "b": delivering})
    labels = [line.get_label() for line in figure.axes[0].lines if not line.get_label().startswith("_")]
    assert labels == ["a: commanded", "b: commanded", "b: delivered"]
    assert figure.legends and not figure.axes[0].get_legend()  # below the panels, not over a peak


def test_the_desired_path_is_drawn_on_top_thin_and_dashed():
    (axes,) = draw_tracking({"with FA": _frame(), "without FA": _frame()}).axes
    desired = next(line for line in axes.lines if line.get_label() == "desired")
    tracks = [line for line in axes.lines if line.get_label() in ("with FA", "without FA")]
    assert all(desired.get_zorder() > track.get_zorder() for track in tracks)
    assert desired.get_linestyle() == "--" and desired.get_linewidth() < min(
        t.get_linewidth() for t in tracks
    )


def test_fig_15_clips_a_diverging_run_and_says_so():
    steady, diverging = _frame(), _frame()
    diverging["x"] = np.linspace(0.0, 500.0, len(diverging))
    track, _ = draw_comparison({"cascaded": steady, "rbf-nn": diverging}).axes
    labels = [text.get_text() for text in track.get_legend().get_texts()]
    assert labels == ["cascaded", "rbf-nn (leaves the axes)", "desired"]
    # the desired circle spans x in [-1, 1]; the steady run starts at x = 1.1, just outside it
    assert track.get_xlim() == pytest.approx((-1.0 - TRACK_MARGIN, 1.1 + TRACK_MARGIN), abs=0.01)
    assert "rbf-nn clipped" in track.get_title()


def test_the_fault_labels_sit_above_every_curve_of_their_panel():
    run = _frame()
    run["e_x"] = np.linspace(0.0, 1.0, len(run))  # a curve that rises to the top of the data range
    top = draw_errors({"with FA": run}).axes[0]
    figure = top.figure
    figure.canvas.draw()
    curve_top = top.transData.transform((0.0, 1.0))[1]  # the curve's highest point, in pixels
    labels = [text.get_window_extent(figure.canvas.get_renderer()) for text in top.texts]
    assert len(labels) == 2 and all(box.y0 > curve_top for box in labels)


def test_fig_15_error_axis_has_plain_tick_labels():
    _, error = draw_comparison({"cascaded": _frame()}).axes
    formatter = error.yaxis.get_major_formatter()
    assert [formatter(x) for x in (0.00001, 0.01, 1.0, 10.0)] == ["0.00001", "0.01", "1", "10"]
