"""The 6-DOF figures: what they draw, read back from the Figure objects, and the files they write."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from closedloop.plots import (
    VEHICLE_FIGURES,
    draw_delivered,
    draw_pose_errors,
    draw_thrust_bounds,
    draw_track_views,
    scenario_figures,
    weight_changes,
    weight_phases,
)
from plant import vehicles

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
HEAVY = vehicles.get("bluerov2-heavy")


def _frame(offset: float = 0.1, steps: int = 41, dt: float = 0.5) -> pd.DataFrame:
    """A 20 s 6-DOF run of 8 thrusters: thruster 5 dead from 10 s, thruster 1 at half from 15 s."""
    t = np.arange(steps) * dt
    frame = pd.DataFrame({"t": t, "x_d": np.cos(t / 5), "y_d": np.sin(t / 5), "z_d": 1.0 + 0.05 * t})
    for axis in "xyz":
        frame[axis] = frame[f"{axis}_d"] + offset
        frame[f"e_{axis}"] = -offset
    frame["e_pos"] = np.sqrt(3) * offset  # as simulate() records it: the norm of e_x, e_y, e_z
    frame["e_phi"] = -0.1  # as simulate() records it, wrapped to [-pi, pi)
    frame["e_theta"], frame["e_psi"] = 0.02, -0.03
    for i in range(1, 9):
        frame[f"thrust_{i}"] = 0.25 * offset * i
        frame[f"delivered_{i}"] = 0.2 * offset * i
        weight = np.ones(steps)
        if i == 5:
            weight[t >= 10.0] = 0.0
        if i == 1:
            weight[t >= 15.0] = 0.5
        frame[f"weight_{i}"] = weight
    frame.attrs["vehicle"] = "bluerov2-heavy"
    return frame


@pytest.fixture(scope="module")
def runs():
    return {"with FA": _frame(0.1), "without FA": _frame(0.3)}


def _labels(figure) -> list[str]:
    return [text.get_text() for legend in figure.legends for text in legend.get_texts()]


def test_the_track_is_seen_from_above_and_the_side_with_the_desired_path_dashed_on_top(runs):
    figure = draw_track_views(runs, "helix")
    top, side, error = figure.axes
    assert [ax.get_title() for ax in (top, side, error)] == [
        "from above (north up)",
        "from the side",
        "position error (below 1 µm: at 1 µm)",
    ]
    for ax, (horizontal, vertical) in ((top, ("y_d", "x_d")), (side, ("x_d", "z_d"))):
        lines = {line.get_label(): line for line in ax.get_lines()}
        desired = lines["desired"]
        assert desired.get_linestyle() == "--"
        assert desired.get_zorder() > max(lines[label].get_zorder() for label in ("with FA", "without FA"))
        np.testing.assert_allclose(desired.get_xdata(), runs["with FA"][horizontal])
        np.testing.assert_allclose(desired.get_ydata(), runs["with FA"][vertical])
    widths = [
        line.get_linewidth() for line in top.get_lines() if line.get_label() in ("with FA", "without FA")
    ]
    assert widths[0] > widths[1]  # the later run drawn thinner, so the earlier one shows under it
    lower, upper = side.get_ylim()
    assert lower > upper  # depth (z down) drawn pointing down
    assert side.get_xlim() == pytest.approx(top.get_ylim())  # x north: the same scale in both views
    assert _labels(figure) == ["with FA", "without FA", "desired", "desired at the end"]


def test_the_position_error_is_drawn_over_time_on_a_log_scale_with_every_fault_phase(runs):
    error = draw_track_views(runs).axes[2]
    assert error.get_yscale() == "log"
    with_fa = next(line for line in error.get_lines() if line.get_label() == "with FA")
    np.testing.assert_allclose(with_fa.get_ydata(), np.sqrt(3) * 0.1)
    assert [text.get_text() for text in error.texts] == ["healthy", "w5 1→0", "w1 1→0.5"]


def test_pose_errors_draw_six_panels_angles_in_degrees_and_fault_changes(runs):
    figure = draw_pose_errors(runs)
    panels = [ax for ax in figure.axes if ax.get_ylabel()]
    assert [ax.get_ylabel() for ax in panels] == [
        "e_x [m]",
        "roll e_phi [deg]",
        "e_y [m]",
        "pitch e_theta [deg]",
        "e_z [m]",
        "yaw e_psi [deg]",
    ]
    roll = next(ax for ax in panels if ax.get_ylabel().startswith("roll"))
    data = [line for line in roll.get_lines() if line.get_label() == "with FA"]
    np.testing.assert_allclose(data[0].get_ydata(), np.degrees(-0.1))
    dashed = {line.get_xdata()[0] for line in roll.get_lines() if line.get_linestyle() == "--"}
    assert dashed == {10.0, 15.0}
    assert _labels(figure) == ["with FA", "without FA"]


def test_weight_changes_name_only_the_weights_that_change():
    assert weight_changes(_frame()) == [(10.0, "w5 1→0"), (15.0, "w1 1→0.5")]


def test_the_first_fault_phase_is_named_too():
    assert weight_phases(_frame()) == [(0.0, "healthy"), (10.0, "w5 1→0"), (15.0, "w1 1→0.5")]
    dead = _frame()
    dead["weight_3"] = 0.0
    assert weight_phases(dead)[0] == (0.0, "w3 0")


def test_panels_that_compare_share_their_scale(runs):
    errors = draw_pose_errors(runs)
    by_label = {ax.get_ylabel(): ax for ax in errors.axes}
    metres = [by_label[f"e_{axis} [m]"].get_ylim() for axis in "xyz"]
    degrees = [
        by_label[name].get_ylim() for name in ("roll e_phi [deg]", "pitch e_theta [deg]", "yaw e_psi [deg]")
    ]
    assert metres[0] == metres[1] == metres[2] and degrees[0] == degrees[1] == degrees[2]
    assert metres[0] != degrees[0]  # metres and degrees are not forced onto one scale
    for figure in (draw_delivered(runs), draw_thrust_bounds(runs)):
        limits = {ax.get_ylim() for ax in figure.axes if ax.get_visible()}
        assert len(limits) == 1


def test_thrust_bounds_are_the_vehicle_s_asymmetric_bounds(runs):
    figure = draw_thrust_bounds(runs)
    panels = [ax for ax in figure.axes if ax.get_visible() and ax.get_ylabel()]
    assert len(panels) == 8
    lower, upper = HEAVY.bounds
    for j, ax in enumerate(panels):
        horizontal = [line for line in ax.get_lines() if list(line.get_xdata()) == [0, 1]]  # axhline
        flat = sorted(float(line.get_ydata()[0]) for line in horizontal)
        assert flat == pytest.approx([lower[j], upper[j]])
        assert lower[j] == pytest.approx(-4.1 / 5.25)
    assert panels[4].get_ylabel() == "T5 (bow-starboard-v)"
    assert _labels(figure) == ["with FA: commanded", "without FA: commanded", "bounds [lower, upper]"]


def test_delivered_is_drawn_dashed_next_to_the_commanded_thrust(runs):
    figure = draw_delivered(runs)
    t5 = next(ax for ax in figure.axes if ax.get_ylabel().startswith("T5"))
    by_label = {line.get_label(): line for line in t5.get_lines()}
    np.testing.assert_allclose(by_label["with FA: delivered"].get_ydata(), 0.2 * 0.1 * 5)
    np.testing.assert_allclose(by_label["with FA: commanded"].get_ydata(), 0.25 * 0.1 * 5)
    assert by_label["with FA: delivered"].get_linestyle() == "--"
    assert _labels(figure) == [
        "with FA: commanded",
        "with FA: delivered",
        "without FA: commanded",
        "without FA: delivered",
    ]


def test_vehicle_figures_writes_the_four_pngs(tmp_path, runs):
    written = scenario_figures("helix", runs, tmp_path)  # the one figure entry, for every scenario
    assert [path.name for path in written] == [figure.file for figure in VEHICLE_FIGURES]
    for path in written:
        assert path.read_bytes()[:8] == PNG_SIGNATURE


def test_the_figures_of_a_vehicle_of_your_own_are_drawn_when_it_is_passed_in(tmp_path):
    run = _frame()
    run.attrs["vehicle"] = "mine"  # not registered
    with pytest.raises(KeyError, match="unknown vehicle 'mine'"):
        scenario_figures("helix", {"mine": run}, tmp_path)
    written = scenario_figures("helix", {"mine": run}, tmp_path, vehicle=HEAVY)
    assert [path.name for path in written] == [figure.file for figure in VEHICLE_FIGURES]


def test_a_vehicle_of_your_own_is_passed_in_for_its_bounds():
    run = _frame()
    run.attrs["vehicle"] = "mine"  # not registered
    with pytest.raises(KeyError, match="unknown vehicle 'mine'"):
        draw_thrust_bounds({"mine": run})
    figure = draw_thrust_bounds({"mine": run}, vehicle=HEAVY)
    assert len([ax for ax in figure.axes if ax.get_visible() and ax.get_ylabel()]) == 8
    assert draw_delivered({"mine": run}, vehicle=HEAVY).axes
