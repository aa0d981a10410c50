"""Identification on an excited run: ``fault_knowledge="identified"``'s estimator recovers weights that we
set (the oracle), on a steady manoeuvre that without excitation leaves them unidentified; its detector
isolates the faulty thruster."""

from __future__ import annotations

import numpy as np
import pytest

import allocators
from allocators.excitation import Excitation, Excited
from closedloop.fault_knowledge import Identifier
from estimation.faults import FaultEstimatorSettings
from estimation.isolation import IsolatingDetector, IsolationSettings
from plant import vehicles
from plant.integrators import rk4_step

DT = 0.01


def steady_run(name: str, weights: np.ndarray, excitation: Excitation | None, seconds: float) -> np.ndarray:
    """w_hat over a run with a constant demand on the true model (no model error, no noise): (N, m)."""
    vehicle = vehicles.get(name)
    allocator = allocators.create("linf", vehicle.effectiveness, bounds=vehicle.bounds)
    excited = None if excitation is None else Excited(allocator, excitation)
    identifier = Identifier(vehicle.rhs, vehicle.effectiveness, vehicle.force_scale, DT, None, None)
    demand = np.linspace(0.25, -0.1, vehicle.dofs)  # steady: thrust constant, the vehicle at terminal speed
    state = np.zeros(2 * vehicle.dofs)
    told = np.ones(vehicle.thruster_count)
    history = []
    for k in range(round(seconds / DT)):
        allocation = allocator.allocate(demand, told)
        if excited is not None:
            allocation = excited.excite(allocation, k * DT)
        estimate = identifier.update(k * DT, state, allocation.thrust)
        history.append(estimate.weights)
        if np.max(np.abs(estimate.weights - told)) > 0.02:  # the loop's deadband
            told = np.array(estimate.weights)
        tau = vehicle.force(weights * allocation.thrust)
        state = rk4_step(lambda x, tau=tau: vehicle.rhs(x, tau), state, DT)
    return np.array(history)


@pytest.mark.parametrize(
    ("name", "weights"),
    [("odin", np.array([1.0, 0.75, 0.5, 1.0])), ("bluerov2-heavy", np.array([0.5, 1, 1, 1, 0.6, 1, 1, 1.0]))],
)
def test_excitation_identifies_every_weight_on_a_steady_manoeuvre(name, weights):
    excited = steady_run(name, weights, Excitation(amplitude=0.15), 25.0)
    assert np.max(np.abs(excited[-1] - weights)) < 0.05


def test_without_excitation_a_steady_manoeuvre_leaves_odin_unidentified():
    """The contrast that makes the test above mean something: the same run, no excitation."""
    weights = np.array([1.0, 0.75, 0.5, 1.0])
    steady = steady_run("odin", weights, None, 25.0)
    assert np.max(np.abs(steady[-1] - weights)) > 0.1


def test_the_detector_isolates_the_column_the_residual_points_along():
    """A residual along thruster 2's column only: thruster 2 may be declared, thruster 3 (also low) not."""
    rng = np.random.default_rng(1)
    settings = FaultEstimatorSettings(dt=DT, hold=0.1)
    detector = IsolatingDetector(4, settings, IsolationSettings(warmup=0.0))
    weights = np.array([1.0, 0.4, 0.5, 1.0])  # both 2 and 3 above the detect threshold of 0.3
    confidence = np.full(4, 0.9)
    for k in range(100):
        regressor = rng.normal(size=(3, 4))
        innovation = regressor[:, 1] * -0.6  # explained by column 2 alone
        detector.update(k * DT, weights, confidence, innovation, regressor)
    assert [d.thruster for d in detector.detections] == [1]


def test_no_alarm_is_raised_during_the_warmup():
    detector = IsolatingDetector(4, FaultEstimatorSettings(dt=DT, hold=0.0), IsolationSettings(warmup=1.0))
    regressor = np.eye(3, 4)
    for k in range(90):
        detector.update(k * DT, np.array([0.0, 1, 1, 1]), np.full(4, 0.9), regressor[:, 0], regressor)
    assert detector.detections == ()
    for k in range(90, 120):
        detector.update(k * DT, np.array([0.0, 1, 1, 1]), np.full(4, 0.9), regressor[:, 0], regressor)
    assert [(d.thruster, d.time) for d in detector.detections] == [(0, 1.0)]


def test_normalised_weights_read_only_the_ratios():
    """A drag model off by a factor scales every theta alike: the ratios are the weights."""
    from closedloop.fault_knowledge import normalised

    np.testing.assert_allclose(normalised(np.array([1.8, 0.9, 1.8, 0.0])), [1.0, 0.5, 1.0, 0.0])
    np.testing.assert_allclose(normalised(np.array([-0.1, 0.5, 0.25])), [0.0, 1.0, 0.5])
    np.testing.assert_array_equal(normalised(np.array([-1.0, 0.0])), [0.0, 0.0])


def test_identified_knowledge_runs_in_the_loop_and_leaves_estimated_alone():
    from closedloop.simulate import simulate

    identified = simulate("circle", fault_knowledge="identified", duration=3.0, conditions="lab-tank")
    assert identified.attrs["fault_knowledge"] == "identified"
    assert {d["thruster"] for d in identified.attrs["detections"]} <= {1}  # only the truly dead thruster 1
    w_hat = identified[[f"w_hat_{i}" for i in range(1, 5)]].to_numpy()
    assert np.all((w_hat >= 0.0) & (w_hat <= 1.0))
