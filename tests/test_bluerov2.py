"""auv_alloc.experiments on the BlueROV2 Heavy: its figure runs and study, and what their tables measure."""

from __future__ import annotations

import math
import re

import numpy as np
import pandas as pd
import pytest

import allocators
from auv_alloc import experiments, runs
from auv_alloc.experiments import figure_runs, settled, study_runs
from auv_alloc.runs import RunSpec
from closedloop import simulate

# -- which runs ----------------------------------------------------------------------------------------


def test_a_faulted_scenario_runs_with_and_without_accommodation():
    specs = figure_runs("helix")
    assert [(s.label, s.allocator, s.accommodating) for s in specs] == [
        ("with FA (linf)", "linf", True),
        ("without FA (pinv)", "pinv", False),
    ]
    compared = figure_runs("lawnmower", compare=True, rate_box=True, duration=5.0)
    assert [s.allocator for s in compared] == ["linf", "qp", "hybrid", "pinv"]
    assert all(s.rate_box and s.duration == 5.0 for s in compared)
    assert compared[0].label == "with FA (linf), rate box"
    assert [s.label for s in figure_runs("helix", accommodated=False)] == ["without FA (pinv)"]


def test_a_healthy_twin_runs_cascaded_and_pid():
    specs = figure_runs("helix-healthy")
    assert [(s.label, s.controller, s.allocator) for s in specs] == [
        ("cascaded", "cascaded", "linf"),
        ("pid", "pid", "linf"),
    ]
    assert [s.controller for s in figure_runs("helix-healthy", controller="pid")] == ["pid"]


@pytest.mark.parametrize(
    ("kwargs", "error", "message"),
    [
        ({"scenario": "spiral"}, KeyError, "valid names: circle, circle-healthy, sinusoid"),
        ({"scenario": "helix", "controller": "adaptive"}, ValueError, "unknown controller 'adaptive'"),
        ({"scenario": "helix", "allocator": "magic"}, allocators.UnknownAllocatorError, "'magic'"),
        ({"scenario": "helix", "duration": 0.0}, ValueError, "duration must be positive"),
        ({"scenario": "helix", "vehicle": "odin"}, ValueError, "vehicle 'odin' has 3 DOF"),
        ({"scenario": "helix-healthy", "compare": True}, ValueError, "has no fault"),
        ({"scenario": "station-keeping-healthy", "accommodated": False}, ValueError, "has no fault"),
    ],
)
def test_bad_requests_are_refused_before_anything_runs(kwargs, error, message):
    with pytest.raises(error, match=re.escape(message)):
        figure_runs(**kwargs)


def test_the_study_covers_every_method_with_and_without_the_box_and_the_healthy_controllers():
    specs = study_runs(shared=False)
    faulted = [s for s in specs if experiments.is_faulted(s.scenario)]
    expected = {
        (scenario, allocator, allocator != "pinv", box)
        for scenario in ("helix", "lawnmower", "station-keeping", "helix-fast")
        for allocator in ("linf", "qp", "hybrid", "pinv")
        for box in (False, True)
    }
    assert {(s.scenario, s.allocator, s.accommodating, s.rate_box) for s in faulted} == expected
    assert len(faulted) == len(expected)
    healthy = [(s.scenario, s.controller) for s in specs if not experiments.is_faulted(s.scenario)]
    assert healthy == [
        ("helix-healthy", "cascaded"),
        ("helix-healthy", "pid"),
        ("helix-fast-healthy", "cascaded"),
        ("helix-fast-healthy", "pid"),
    ]


def test_shared_configurations_are_left_out_of_the_runs_and_filled_into_the_table():
    run = [(s.scenario, s.allocator, s.rate_box) for s in study_runs()]
    assert ("helix", "hybrid", True) not in run and ("helix", "linf", True) in run
    assert ("helix", "hybrid", False) in run
    linf_box = simulate("helix", allocator="linf", rate_box=True, duration=11.0)
    plain = simulate("helix", allocator="linf", duration=11.0)
    table = experiments.study_table([linf_box, plain])
    assert list(zip(table.allocator, table.rate_box, strict=True)) == [
        ("linf", False),
        ("linf", True),
        ("hybrid", True),
    ]
    shared, sharer = table.iloc[2], table.iloc[1]
    assert shared["note"] and not sharer["note"]
    assert shared["max_roll_deg"] == sharer["max_roll_deg"]
    assert "hybrid (= linf)" in experiments.study_markdown(table)


def test_the_pool_starts_the_lp_runs_first():
    boxed = RunSpec("helix", "a", "linf", rate_box=True)
    assert runs.expected_cost(boxed) > runs.expected_cost(RunSpec("lawnmower", "b", "linf"))


# -- what a run measured -------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def short_helix() -> pd.DataFrame:
    return simulate("helix", allocator="linf", duration=12.0)


def test_errors_are_taken_from_10_s_on(short_helix):
    found = settled(short_helix)
    after = short_helix[short_helix.t >= 10.0 - 1e-9]
    assert found["window_start"] == 10.0 and len(after) == 200
    assert found["rms_position_error"] == pytest.approx(math.sqrt((after.e_pos**2).mean()))
    assert found["max_roll_error"] == pytest.approx(after.e_phi.abs().max())


def test_a_run_shorter_than_the_transient_is_measured_whole():
    run = simulate("helix", allocator="linf", duration=2.0)
    found = settled(run)
    assert found["window_start"] == 0.0
    assert found["max_position_error"] == pytest.approx(run.e_pos.max())


def test_the_table_is_in_centimetres_and_degrees_and_states_its_conditions(short_helix):
    (row,) = experiments.window_table({"with FA (linf)": short_helix}).to_dict("records")
    found = settled(short_helix)
    assert row["max_position_cm"] == pytest.approx(100.0 * found["max_position_error"])
    assert row["max_pitch_deg"] == pytest.approx(math.degrees(found["max_pitch_error"]))
    assert (row["vehicle"], row["dt_s"], row["window"], row["sensing"]) == (
        "bluerov2-heavy",
        0.01,
        "t >= 10 s",
        "ideal",
    )


def test_at_a_bound_counts_commanded_thrust_at_the_asymmetric_bounds(short_helix):
    run = short_helix.copy()
    run.attrs = dict(short_helix.attrs)
    lower = -4.1 / 5.25
    run.loc[run.t >= 11.0, "thrust_3"] = lower  # the second half of the window at the reverse bound
    assert settled(run)["at_bound_fraction"] == pytest.approx(0.5)
    assert settled(short_helix)["at_bound_fraction"] == 0.0


def test_hybrid_in_the_rate_box_is_linf_s_exact_lp():
    # hybrid takes static bounds only and falls back to the exact LP in the box: the study's boxed hybrid
    # rows are linf's, thrust for thrust
    linf = simulate("helix-fast", allocator="linf", rate_box=True, duration=1.0)
    hybrid = simulate("helix-fast", allocator="hybrid", rate_box=True, duration=1.0)
    thrust = [f"thrust_{i}" for i in range(1, 9)]
    np.testing.assert_array_equal(linf[thrust].to_numpy(), hybrid[thrust].to_numpy())
    assert hybrid.status.str.contains("exact LP in the box").all()


def test_the_study_table_keeps_faulted_runs_and_the_healthy_table_the_rest(short_helix):
    healthy = simulate("helix-healthy", allocator="linf", controller="pid", duration=1.0)
    assert experiments.study_table([short_helix, healthy])["scenario"].tolist() == ["helix"]
    assert experiments.healthy_table([short_helix, healthy])["controller"].tolist() == ["pid"]
    text = experiments.study_markdown(experiments.study_table([short_helix]))
    assert "| helix " in text and "linf" in text and "max roll / pitch / yaw [deg]" in text
