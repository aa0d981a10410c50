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


def test_null_space_groups_are_the_blocks_of_a_block_diagonal_effectiveness():
    """Hand-solved: B = [[1, 1, 0, 0], [0, 0, 1, 1]] has null(B) = span{(1, -1, 0, 0), (0, 0, 1, -1)}, so
    P = N N^T is block diagonal and the groups are {0, 1} and {2, 3}; a row coupling thrusters 1 and 2
    (third row (0, 1, 1, 0)) leaves null(B) = span{(1, -1, 1, -1)}, one group of all."""
    from closedloop.fault_knowledge import null_space_groups

    split = null_space_groups(np.array([[1.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 1.0]]))
    assert [g.tolist() for g in split] == [[0, 1], [2, 3]]
    coupled = null_space_groups(np.array([[1.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 1.0], [0.0, 1.0, 1.0, 0.0]]))
    assert [g.tolist() for g in coupled] == [[0, 1, 2, 3]]


def test_null_space_groups_fall_back_to_one_group_when_a_thruster_cannot_be_excited():
    """A square, invertible B has null(B) = {0}: no thruster can be excited, so no group of its own."""
    from closedloop.fault_knowledge import null_space_groups

    assert [g.tolist() for g in null_space_groups(np.array([[1.0, 0.5], [0.0, 1.0]]))] == [[0, 1]]


def test_null_space_groups_of_the_heavy_are_its_horizontals_and_its_verticals():
    """The Heavy's null vectors, checked by hand on B's rows: (1, 1, 1, 1, 0, 0, 0, 0) (the horizontals'
    x, y, yaw, roll and pitch entries cancel in pairs) and (0, 0, 0, 0, 1, -1, -1, 1) (the verticals')."""
    from closedloop.fault_knowledge import null_space_groups

    b = vehicles.get("bluerov2-heavy").effectiveness
    for vector in (np.r_[np.ones(4), np.zeros(4)], np.r_[np.zeros(4), 1.0, -1.0, -1.0, 1.0]):
        np.testing.assert_allclose(b @ vector, 0.0, atol=1e-12)
    assert [g.tolist() for g in null_space_groups(b)] == [[0, 1, 2, 3], [4, 5, 6, 7]]
    assert [g.tolist() for g in null_space_groups(vehicles.get("odin").effectiveness)] == [[0, 1, 2, 3]]


def test_a_common_factor_on_a_null_space_group_is_invisible_to_the_excitation():
    """The reason for reading ratios per group: with n = diag(w_hat)^-1 N a in the null space of
    B diag(w_hat), an error delta = alpha w_hat on the Heavy's horizontals moves B diag(delta) n by 0,
    while an error on one horizontal alone does not."""
    b = vehicles.get("bluerov2-heavy").effectiveness
    w_hat = np.array([0.5, 1.0, 0.9, 1.0, 0.2, 1.0, 1.0, 0.8])
    basis = np.linalg.svd(b * w_hat)[2][6:].T  # null(B diag(w_hat)), two vectors
    rng = np.random.default_rng(0)
    excitation = basis @ rng.normal(size=(2, 20))  # thrust moves n(t), 20 instants
    on_group = np.r_[0.3 * w_hat[:4], np.zeros(4)]
    assert np.max(np.abs(b @ (on_group[:, None] * excitation))) < 1e-12
    one = np.r_[0.3 * w_hat[0], np.zeros(7)]
    assert np.max(np.abs(b @ (one[:, None] * excitation))) > 1e-3


def test_normalised_reads_the_ratios_within_each_group():
    from closedloop.fault_knowledge import normalised

    groups = [np.array([0, 1]), np.array([2, 3])]
    np.testing.assert_allclose(normalised(np.array([0.9, 0.45, 0.6, 0.3]), groups), [1.0, 0.5, 1.0, 0.5])
    np.testing.assert_allclose(normalised(np.array([0.9, 0.45, -0.1, 0.0]), groups), [1.0, 0.5, 0.0, 0.0])
    np.testing.assert_allclose(normalised(np.array([0.9, 0.45, 0.6, 0.3])), [1.0, 0.5, 2 / 3, 1 / 3])


def test_identified_reads_a_factor_on_the_heavys_horizontals_as_healthy_verticals():
    """The Heavy on the true model with thruster 1 at 0.5, except that every horizontal gives 0.8 of its
    thrust more (an unmodelled factor on the horizontal group, as a drag error per DOF reads). The
    horizontals' effective weights are 0.4, 0.8, 0.8, 0.8: per group their ratios (0.5, 1, 1, 1) and the
    verticals' (1, 1, 1, 1) are the oracle; one global ratio would read the horizontals 0.4, 0.8, 0.8, 0.8."""
    weights = np.array([0.5, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0])
    factor = np.r_[np.full(4, 0.8), np.ones(4)]
    history = steady_run("bluerov2-heavy", weights * factor, Excitation(amplitude=0.15), 25.0)
    np.testing.assert_allclose(history[-1], weights, atol=0.05)


def heavy_linear_identification(restart: bool, onset: float, seconds: float) -> tuple[np.ndarray, tuple]:
    """``Identifier`` on a noise-free linear 6-DOF model with the Heavy's B, M nu' = scale B diag(w) T - D nu,
    open loop: a steady surge and heave demand (the verticals hold like thrusts, so their columns are
    alike) plus a multi-sine along null(B); thruster 5 (index 4) dead from ``onset``. (w_hat per step,
    detections)."""
    b = vehicles.get("bluerov2-heavy").effectiveness
    mass = np.array([30.0, 40.0, 50.0, 2.0, 3.0, 4.0])
    damping = np.array([20.0, 25.0, 30.0, 1.0, 1.5, 2.0])
    scale = np.array([60.0, 60.0, 80.0, 8.0, 8.0, 6.0])

    def rhs(state: np.ndarray, tau: np.ndarray) -> np.ndarray:
        return np.concatenate([state[6:], (tau - damping * state[6:]) / mass])

    null = np.linalg.svd(b)[2][6:].T
    steady = np.linalg.pinv(b) @ np.array([0.1, 0.0, 0.2, 0.0, 0.0, 0.0])
    identifier = Identifier(rhs, b, scale, DT, None, None, restart=restart)
    state = np.zeros(12)
    truth = np.ones(8)
    history = []
    for k in range(round(seconds / DT)):
        t = k * DT
        truth[4] = 0.0 if t >= onset else 1.0
        command = steady + 0.3 * null @ np.sin(2.0 * np.pi * np.array([0.17, 0.29]) * t)
        estimate = identifier.update(t, state, command)
        history.append(estimate.weights)
        tau = scale * (b @ (truth * command))
        state = rk4_step(lambda x, tau=tau: rhs(x, tau), state, DT)
    return np.array(history), estimate.detections


def test_the_restart_on_a_detection_brings_every_weight_back_to_the_truth():
    """Thruster 5 dies at 5 s; the isolating detector names it (the same instant with or without the
    restart: the restart acts only after a detection). The oracle is the synthetic truth: with the
    restart every weight is within 0.05 of it at 9.99 s (measured 0.03), while the plain RLS still has
    the healthy verticals dragged down (measured 0.24 off) and thruster 5 above 0.15 (0.17)."""
    truth = np.r_[np.ones(4), 0.0, np.ones(3)]
    restarted, found = heavy_linear_identification(True, 5.0, 10.0)
    plain, found_plain = heavy_linear_identification(False, 5.0, 10.0)
    assert [d.thruster for d in found] == [d.thruster for d in found_plain] == [4]
    assert found[0].time == found_plain[0].time
    assert np.max(np.abs(restarted[-1] - truth)) < 0.05, restarted[-1]
    assert np.max(np.abs(plain[-1] - truth)) > 0.15, plain[-1]


def test_the_explained_share_is_one_along_a_column_zero_across_it_and_one_over_k_for_a_random_direction():
    """Geometry as the oracle: a residual e = Phi_2 delta is all explained by thruster 2's column; in the
    DOF space orthogonal to column 3 (Phi_3 fixed), column 3 explains none of it; a persistent residual
    of random direction in k' = 6 DOFs gives a fixed column e's squared cosine with it, 1 / 6 on average
    over directions (the mean of 1000 within 0.02)."""
    rng = np.random.default_rng(3)
    settings = FaultEstimatorSettings(dt=DT)
    along = IsolatingDetector(4, settings, IsolationSettings())
    for k in range(200):
        regressor = rng.normal(size=(3, 4))
        regressor[:, 3] = [0.0, 0.0, 1.0]
        along.update(k * DT, np.ones(4), np.ones(4), regressor[:, 1] * -0.5, regressor)
    share = along.explained_share()
    assert share[1] == pytest.approx(1.0, abs=1e-9)
    orthogonal = IsolatingDetector(4, settings, IsolationSettings())
    for k in range(200):
        regressor = rng.normal(size=(3, 4))
        regressor[:, 3] = [0.0, 0.0, 1.0]
        orthogonal.update(k * DT, np.ones(4), np.ones(4), np.array([0.4, -0.2, 0.0]), regressor)
    assert orthogonal.explained_share()[3] == pytest.approx(0.0, abs=1e-12)
    column = np.eye(6, 1)
    shares = []
    for _ in range(1000):
        random = IsolatingDetector(1, settings, IsolationSettings())
        random.update(0.0, np.ones(1), np.ones(1), rng.normal(size=6), column)
        shares.append(random.explained_share()[0])
    assert np.mean(shares) == pytest.approx(1.0 / 6.0, abs=0.02)  # standard error 0.006
