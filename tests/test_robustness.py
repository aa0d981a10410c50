"""The closed loop under the worst: thrusters killed one by one down to none, and bad arguments."""

from __future__ import annotations

import numpy as np
import pytest

import closedloop
from allocators import ODIN_EFFECTIVENESS
from allocators.errors import UnknownAllocatorError
from closedloop import Circle, Scenario
from plant.faults import FaultSchedule

KILL_ALL = Scenario(
    "kill-all",
    Circle(),
    initial=(0.0, -1.0, 0.0),
    duration=12.5,
    faults=FaultSchedule(
        weights=((1, 1, 1, 1), (0, 1, 1, 1), (0, 0, 1, 1), (0, 0, 0, 1), (0, 0, 0, 0)),
        ends=(2.5, 5.0, 7.5, 10.0),
    ),
)


@pytest.mark.parametrize(
    ("allocator", "accommodation"),
    [("linf", True), ("hybrid", True), ("qp-osqp", True), ("wpinv", True), ("pinv", False)],
)
def test_the_loop_survives_losing_every_thruster_and_reports_each_phase(allocator, accommodation):
    knowledge = "true" if accommodation else "none"
    run = closedloop.simulate(KILL_ALL, allocator=allocator, fault_knowledge=knowledge)
    states = run[["x", "y", "psi", "u", "v", "r"]].to_numpy()
    thrust = run[[f"thrust_{i}" for i in range(1, 5)]].to_numpy()
    assert np.isfinite(states).all() and np.isfinite(thrust).all()
    assert np.abs(thrust).max() <= 1.0
    # what the allocator reports is what its thrust gives: achieved = B diag(w_known) T (Eq. 16), and
    # feasible exactly where the demand is met to the allocator's tolerance 1e-6
    known = run[[f"known_weight_{i}" for i in range(1, 5)]].to_numpy()
    achieved = run[["achieved_X", "achieved_Y", "achieved_N"]].to_numpy()
    np.testing.assert_allclose(achieved, (known * thrust) @ ODIN_EFFECTIVENESS.T, rtol=0, atol=1e-12)
    demand = run[["demand_X", "demand_Y", "demand_N"]].to_numpy()
    assert (run["feasible"].to_numpy() == (np.abs(demand - achieved).max(axis=1) <= 1e-6)).all()
    true = run[[f"weight_{i}" for i in range(1, 5)]].to_numpy()
    if accommodation:  # a thruster known dead is commanded nothing
        assert np.all(thrust[true == 0.0] == 0.0)
    summary = closedloop.report(run)
    assert summary.finite
    assert [phase.weights for phase in summary.phases] == [
        tuple(map(float, w)) for w in KILL_ALL.faults.weights
    ]
    assert summary.phases[-1].unmet_steps == summary.phases[-1].steps  # nothing left to push with
    text = str(summary)
    assert "finite throughout" in text and text.count("W = diag(") == 5


def test_with_no_thruster_left_linf_commands_nothing_and_says_why():
    run = closedloop.simulate(KILL_ALL, allocator="linf")
    last = run[run["t"] > 10.0]
    assert (last[[f"thrust_{i}" for i in range(1, 5)]].to_numpy() == 0.0).all()
    assert set(last["status"]) == {"rank-deficient, no-thrust"}


@pytest.mark.parametrize(
    ("arguments", "error", "words"),
    [
        ({"scenario": "square"}, KeyError, "valid names: circle, circle-healthy, sinusoid"),
        ({"allocator": "foo"}, UnknownAllocatorError, "valid names: pinv"),
        ({"controller": "lqr"}, KeyError, "valid names: cascaded"),
        ({"dt": 0.0}, ValueError, "dt must be positive"),
        ({"duration": -1.0}, ValueError, "duration must be positive"),
    ],
)
def test_bad_harness_arguments_name_the_problem(arguments, error, words):
    settings = {"scenario": "circle", "duration": 0.1, **arguments}
    with pytest.raises(error) as caught:
        closedloop.simulate(settings.pop("scenario"), **settings)
    assert words in str(caught.value)
