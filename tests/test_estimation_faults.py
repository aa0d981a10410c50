"""The thruster-weight estimator of estimation.faults, on Odin through the EKF and on a 6-DOF linear model.

Conditions (the tests' choices): control and estimation at dt = 10 ms; sensors at 10 Hz, 50 ms late,
'lab-tank' noise (position 1 cm, heading 0.2 deg, velocity 1 cm/s, yaw rate 0.2 deg/s), seed 1; the EKF
of tests/test_estimation_observer.py predicting with the ESTIMATED weights (the coupling the module
recommends); default FaultEstimatorSettings (K_O = 2/s, memory 1.5 s, detect at a 30 % loss held
0.2 s, clear below 15 %). Odin runs open loop under a known thrust sequence that excites every thruster:
a mean surge command plus sinusoids of 0.31, 0.47, 0.73 and 0.59 Hz (amplitude 0.5), distinct so
that diag(T) keeps changing and all four weights are identifiable (at one instant B diag(T) w is blind
to B's null space). The plant applies the true weights; thruster 1 (index 0) fails at t = 5 s.

Detection-delay bound: for a step Delta of the true weight under persistent excitation, the
exponentially weighted least-squares estimate moves as Delta (1 - exp(-t / memory)), so it crosses
the 30 % threshold after memory ln(Delta / (Delta - 0.3)); add the momentum observer's lag 1 / K_O and
the hold. That is 1.23 s for a dead thruster and 2.07 s for a 50 % fault with the defaults.
"""

from __future__ import annotations

from functools import cache, partial

import numpy as np
import pytest

from estimation.faults import FaultEstimate, FaultEstimatorSettings, ThrusterFaultEstimator
from estimation.observer import ExtendedKalmanFilter, ObserverSettings
from plant.dynamics import generalised_force, rhs
from plant.integrators import rk4_step
from plant.parameters import ODIN
from plant.sensors import Sensor, SensorSuite
from plant.vehicle import Plant

DT = 0.01
ONSET = 5.0
POSITION_STD = (0.01, 0.01, float(np.radians(0.2)))
VELOCITY_STD = (0.01, 0.01, float(np.radians(0.2)))
ODIN_RHS = partial(rhs, p=ODIN)
FREQUENCIES = 2.0 * np.pi * np.array([0.31, 0.47, 0.73, 0.59])
PHASES = np.array([0.0, 1.0, 2.0, 3.0])
SURGE = np.linalg.pinv(ODIN.effectiveness) @ np.array([0.1, 0.0, 0.0])
DEFAULTS = FaultEstimatorSettings(dt=DT)
OBSERVER = ObserverSettings(
    acceleration_noise=(0.02, 0.02, 0.03),
    position_noise=(1e-3,) * 3,
    initial_position_std=(0.1,) * 3,
    initial_velocity_std=(0.1,) * 3,
    dt=DT,
    max_delay=0.05,
    angles=(2,),
)


def delay_bound(loss: float, s: FaultEstimatorSettings = DEFAULTS) -> float:
    """memory ln(Delta / (Delta - detect_loss)) + 1 / K_O + hold (module docstring)."""
    return s.memory * np.log(loss / (loss - s.detect_loss)) + 1.0 / s.bandwidth + s.hold


def thrust(t: float, idle: tuple[float, float] | None = None) -> np.ndarray:
    command = np.clip(SURGE + 0.5 * np.sin(FREQUENCIES * t + PHASES), -1.0, 1.0)
    if idle is not None and idle[0] <= t < idle[1]:
        command[0] = 0.0
    return command


@cache
def odin_run(
    weight: float, duration: float = 20.0, seed: int = 1, idle: tuple[float, float] | None = None
) -> tuple[np.ndarray, list[FaultEstimate]]:
    """Thruster 0 at ``weight`` from ONSET on; returns times and the estimator's output per step."""
    plant = Plant(ODIN, dt=DT)
    names = ("x", "y", "psi", "u", "v", "r")
    sensors = SensorSuite((Sensor("nav", names, POSITION_STD + VELOCITY_STD, 0.1, 0.05),), names, DT, seed)
    observer = ExtendedKalmanFilter(ODIN_RHS, OBSERVER, np.zeros(6))
    estimator = ThrusterFaultEstimator(ODIN_RHS, ODIN.effectiveness, ODIN.force_scale, DEFAULTS)
    x = np.zeros(6)
    times = np.arange(round(duration / DT)) * DT
    estimates = []
    for k, t in enumerate(times):
        state = observer.correct(sensors.readings(k, x)).state
        command = thrust(t, idle)
        estimate = estimator.update(t, state, command)
        estimates.append(estimate)
        observer.predict(generalised_force(command, estimate.weights, ODIN))
        true_weights = np.array([weight if t >= ONSET else 1.0, 1.0, 1.0, 1.0])
        x = plant.step(x, command, true_weights)
    return times, estimates


def weights(estimates: list[FaultEstimate]) -> np.ndarray:
    return np.array([e.weights for e in estimates])


@pytest.mark.parametrize("weight", [0.0, 0.5])
def test_a_failed_thruster_is_detected_in_time_and_its_weight_estimated(weight):
    times, estimates = odin_run(weight)
    detections = estimates[-1].detections
    assert [d.thruster for d in detections] == [0], detections
    delay = detections[0].time - ONSET
    # measured (seed 1): 1.00 s dead, 1.35 s at 50 %; bounds 1.23 s and 2.07 s
    assert 0.0 < delay < delay_bound(1.0 - weight), delay
    converged = weights(estimates)[times >= 10.0]
    error = converged - np.array([weight, 1.0, 1.0, 1.0])
    # measured (seed 1, t >= 10 s): max 0.059 (dead) and 0.062 (50 %), RMS <= 0.027 per thruster
    assert np.max(np.abs(error)) < 0.1, np.max(np.abs(error), axis=0)
    assert np.all(np.sqrt(np.mean(error**2, axis=0)) < 0.05)
    assert estimates[-1].alarms.tolist() == [True, False, False, False]


def test_weights_stay_in_the_unit_interval():
    w = np.concatenate([weights(odin_run(0.0)[1]), weights(odin_run(0.5)[1])])
    assert np.all((w >= 0.0) & (w <= 1.0))
    assert w.min() == 0.0  # the clamp is active for a dead thruster


def test_no_false_alarm_in_a_minute_of_healthy_running():
    times, estimates = odin_run(1.0, duration=60.0)
    assert estimates[-1].detections == ()
    loss = 1.0 - weights(estimates)[times >= 2.0]
    assert loss.max() < 0.5 * DEFAULTS.detect_loss, loss.max(axis=0)  # measured 0.083 (seed 1)
    assert np.all(estimates[-1].confidence > 0.9)


def test_an_unexcited_thruster_keeps_its_weight_loses_confidence_and_is_detected_once_driven():
    """Thruster 0 dies at 5 s while commanded 0 until 12 s: unobservable, then observable."""
    times, estimates = odin_run(0.0, idle=(ONSET, 12.0))
    w = weights(estimates)
    confidence = np.array([e.confidence[0] for e in estimates])
    idle = (times >= ONSET) & (times < 12.0)
    assert np.max(np.abs(w[idle, 0] - w[times == ONSET, 0])) < 0.05
    assert confidence[times == 11.99][0] < DEFAULTS.min_confidence < confidence[times == ONSET][0]
    detections = estimates[-1].detections
    assert [d.thruster for d in detections] == [0]
    assert 12.0 < detections[0].time < 12.0 + delay_bound(1.0) + 1.0 / DEFAULTS.bandwidth


def test_no_wind_up_when_a_thruster_idles_for_hundreds_of_memories():
    """Memory 50 ms, thruster 0 idle for 39 s (780 memories): the floor keeps the information invertible.

    Without it lambda^3900 underflows, the information matrix becomes singular (condition ~1e49) and
    the idle weight drifts to 0 with every confidence at 0.
    """
    settings = FaultEstimatorSettings(dt=DT, memory=0.05)
    estimator = ThrusterFaultEstimator(ODIN_RHS, ODIN.effectiveness, ODIN.force_scale, settings)
    plant = Plant(ODIN, dt=DT)
    x = np.zeros(6)
    for k in range(4000):
        command = thrust(k * DT, idle=(1.0, 100.0))
        estimate = estimator.update(k * DT, x, command)
        x = plant.step(x, command, np.ones(4))
    np.testing.assert_allclose(estimate.weights, 1.0, atol=0.01)
    assert estimate.confidence[0] < 1e-6 and np.all(estimate.confidence[1:] > 0.8), estimate.confidence
    assert estimate.detections == ()


def test_estimates_are_frozen_values():
    _, estimates = odin_run(0.0)
    estimate = estimates[-1]
    with pytest.raises(ValueError, match="read-only"):
        estimate.weights[0] = 1.0
    with pytest.raises(AttributeError):
        estimate.time = 0.0
    assert estimates[0].weights.tolist() == [1.0] * 4  # earlier outputs are not views of the state


def test_a_recovered_thruster_clears_its_alarm_and_rearms():
    settings = FaultEstimatorSettings(dt=DT)
    estimator = ThrusterFaultEstimator(ODIN_RHS, ODIN.effectiveness, ODIN.force_scale, settings)
    x = np.zeros(6)
    plant = Plant(ODIN, dt=DT)
    alarms = []
    for k in range(2000):
        t = k * DT
        command = thrust(t)
        alarms.append(estimator.update(t, x, command).alarms[1])
        x = plant.step(x, command, np.array([1.0, 0.0 if 3.0 <= t < 8.0 else 1.0, 1.0, 1.0]))
    alarms = np.array(alarms)
    assert alarms[700] and not alarms[-1]
    assert [d.thruster for d in estimator.update(20.0, x, thrust(20.0)).detections] == [1]


class LinearVehicle:
    """A synthetic 6-DOF vehicle with 8 thrusters: eta' = nu, M nu' = scale B diag(w) T - D nu."""

    mass = np.array([30.0, 40.0, 50.0, 2.0, 3.0, 4.0])
    damping = np.array([20.0, 25.0, 30.0, 1.0, 1.5, 2.0])
    scale = np.array([60.0, 60.0, 80.0, 8.0, 8.0, 6.0])

    def __init__(self) -> None:
        b = np.random.default_rng(11).uniform(-1.0, 1.0, (6, 8))
        self.effectiveness = b / np.sum(np.abs(b), axis=1, keepdims=True)

    def rhs(self, state: np.ndarray, tau: np.ndarray) -> np.ndarray:
        return np.concatenate([state[6:], (tau - self.damping * state[6:]) / self.mass])


def test_generic_six_dof_model_with_eight_thrusters():
    """Noise-free states of a 12-state linear model: thruster 5 at 50 % from 3 s is found exactly."""
    vehicle = LinearVehicle()
    estimator = ThrusterFaultEstimator(vehicle.rhs, vehicle.effectiveness, vehicle.scale, DEFAULTS)
    frequencies = 2.0 * np.pi * np.linspace(0.23, 0.91, 8)
    x = np.zeros(12)
    truth = np.ones(8)
    for k in range(1500):
        t = k * DT
        truth[5] = 0.5 if t >= 3.0 else 1.0
        command = 0.6 * np.sin(frequencies * t + np.arange(8))
        estimate = estimator.update(t, x, command)

        def f(state, command=command):
            return vehicle.rhs(state, vehicle.scale * (vehicle.effectiveness @ (truth * command)))

        k1 = f(x)
        k2 = f(x + 0.5 * DT * k1)
        k3 = f(x + 0.5 * DT * k2)
        x = x + DT / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + f(x + DT * k3))
    np.testing.assert_allclose(estimate.weights, truth, atol=0.02)
    assert [d.thruster for d in estimate.detections] == [5]
    # measured 2.16 s, above the Odin bound of 2.07 s: at each instant B diag(T) w is blind to a 2-D
    # subspace here (8 thrusters, 6 DOF), so separating thruster 5 from the rest takes more distinct
    # thrust patterns (the same run takes 1.7 s with 6 or 7 thrusters). 3 s is a looser bound, chosen
    assert 3.0 < estimate.detections[0].time < 3.0 + 3.0


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"bandwidth": 0.0}, "bandwidth must be positive"),
        ({"bandwidth": 150.0}, "bandwidth \\* dt must be < 1"),
        ({"memory": -1.0}, "memory must be positive"),
        ({"min_excitation": 1.5}, "min_excitation is a normalised thrust"),
        ({"clear_loss": 0.4}, "clear_loss < detect_loss"),
        ({"detect_loss": 1.0}, "detect_loss < 1"),
        ({"hold": np.inf}, "hold must be non-negative"),
        ({"min_confidence": 1.0}, "min_confidence must lie in"),
        ({"dt": np.nan}, "dt must be positive"),
    ],
)
def test_bad_settings_raise_clear_value_errors(changes, message):
    with pytest.raises(ValueError, match=message):
        FaultEstimatorSettings(**changes)


def test_bad_inputs_raise_clear_value_errors():
    with pytest.raises(ValueError, match="finite k x m matrix"):
        ThrusterFaultEstimator(ODIN_RHS, np.ones(4), ODIN.force_scale, DEFAULTS)
    with pytest.raises(ValueError, match="no thruster produces any acceleration"):
        ThrusterFaultEstimator(ODIN_RHS, np.zeros((3, 4)), ODIN.force_scale, DEFAULTS)
    dead_column = ODIN.effectiveness.copy()
    dead_column[:, 2] = 0.0
    with pytest.raises(ValueError, match=r"thrusters \[2\] produce no acceleration"):
        ThrusterFaultEstimator(ODIN_RHS, dead_column, ODIN.force_scale, DEFAULTS)
    estimator = ThrusterFaultEstimator(ODIN_RHS, ODIN.effectiveness, ODIN.force_scale, DEFAULTS)
    with pytest.raises(ValueError, match="thrust \\(4,\\)"):
        estimator.update(0.0, np.zeros(6), np.zeros(3))


def test_the_compiled_recursion_equals_its_numpy_source():
    """The RLS step runs compiled by numba when it is installed and as plain numpy without: the same
    numbers to rounding."""
    from estimation import faults

    if not hasattr(faults._recursion, "py_func"):
        pytest.skip("numba is not installed: only the numpy source runs")
    rng = np.random.default_rng(11)
    dofs, thrusters = 6, 8
    a = rng.standard_normal((thrusters, thrusters))
    arguments = (
        rng.standard_normal(dofs),
        rng.standard_normal(dofs),
        rng.standard_normal(dofs),
        rng.standard_normal(dofs),
        0.01,
        rng.uniform(-1.0, 1.0, thrusters),
        rng.standard_normal(dofs),
        rng.standard_normal((dofs, thrusters)),
        a @ a.T + np.eye(thrusters),
        rng.uniform(0.0, 1.0, thrusters),
        rng.standard_normal((dofs, thrusters)),
        np.array([0, 1, 2, 5]),
        rng.uniform(1.0, 2.0, 4),
        0.98,
        0.993,
        np.diag(rng.uniform(0.01, 0.1, thrusters)),
    )
    for got, want in zip(faults._recursion(*arguments), faults._recursion.py_func(*arguments), strict=True):
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)


def test_the_compiled_health_test_equals_its_numpy_source():
    """w_hat, confidence and the detection counters compiled by numba equal the numpy source."""
    from estimation import faults

    if not hasattr(faults._health, "py_func"):
        pytest.skip("numba is not installed: only the numpy source runs")
    rng = np.random.default_rng(12)
    thrusters = 8
    a = rng.standard_normal((thrusters, thrusters))
    for trial in range(20):
        arguments = (
            rng.uniform(-0.2, 1.2, thrusters),
            np.linalg.inv(a @ a.T + np.eye(thrusters)),
            rng.uniform(0.1, 2.0, thrusters),
            rng.integers(0, 30, thrusters),
            rng.uniform(size=thrusters) < 0.5,
            0.3,
            0.15,
            0.5,
            20,
        )
        for got, want in zip(faults._health(*arguments), faults._health.py_func(*arguments), strict=True):
            assert np.asarray(got).dtype == np.asarray(want).dtype, trial
            np.testing.assert_array_equal(got, want)


def heavy_linear_run(restart_at: float | None) -> np.ndarray:
    """theta per step on :class:`LinearVehicle` with the Heavy's B, noise-free, open loop: a steady surge and
    heave demand (the four verticals hold like thrusts, so their columns are alike) plus a multi-sine
    along null(B); thruster 5 (index 4) dies at 5 s. ``restart_at``: restart thruster 4 then, from theta
    at 4.99 s (the truth, before the death)."""
    from plant import vehicles

    vehicle = LinearVehicle()
    vehicle.effectiveness = vehicles.get("bluerov2-heavy").effectiveness
    null = np.linalg.svd(vehicle.effectiveness)[2][6:].T
    steady = np.linalg.pinv(vehicle.effectiveness) @ np.array([0.1, 0.0, 0.2, 0.0, 0.0, 0.0])
    estimator = ThrusterFaultEstimator(
        vehicle.rhs, vehicle.effectiveness, vehicle.scale, FaultEstimatorSettings(dt=DT, min_excitation=0.02)
    )
    x = np.zeros(12)
    truth = np.ones(8)
    history = []
    for k in range(800):
        t = k * DT
        truth[4] = 0.0 if t >= 5.0 else 1.0
        command = steady + 0.3 * null @ np.sin(2.0 * np.pi * np.array([0.17, 0.29]) * t)
        estimator.update(t, x, command)
        history.append(estimator.parameters)
        if restart_at is not None and k == round(restart_at / DT):
            estimator.restart([4], history[round(4.99 / DT)])
        tau = vehicle.scale * (vehicle.effectiveness @ (truth * command))
        x = rk4_step(lambda state, tau=tau: vehicle.rhs(state, tau), x, DT)
    return np.array(history)


def test_a_restart_after_a_death_returns_the_other_weights_to_the_truth():
    """The oracle is the synthetic truth (1 everywhere, 0 on thruster 5 from 5 s). Half a second after the
    death the RLS has dragged the other verticals down; restarted then from the pre-fault estimate, they
    are within 0.05 of 1 three seconds after the death (measured 0.019) and thruster 5 within 0.15 of 0
    (0.08); the same data without the restart leave a healthy one off by more than 0.15 (measured 0.22)
    and thruster 5 above 0.3 (0.48)."""
    others = np.arange(8) != 4
    restarted = heavy_linear_run(restart_at=5.5)[-1]
    plain = heavy_linear_run(restart_at=None)[-1]
    assert np.max(np.abs(restarted[others] - 1.0)) < 0.05, restarted
    assert abs(restarted[4]) < 0.15, restarted
    assert np.max(np.abs(plain[others] - 1.0)) > 0.15, plain
    assert plain[4] > 0.3, plain


def test_a_restart_clears_only_the_detected_thrusters_information():
    """Straight after a restart of thruster 4 the confidence 1 - delta_4 (Lambda^-1)_44 is 0 (its row and
    column of Lambda are the floor's alone); a thruster not restarted keeps what it had."""
    vehicle = LinearVehicle()
    estimator = ThrusterFaultEstimator(vehicle.rhs, vehicle.effectiveness, vehicle.scale, DEFAULTS)
    frequencies = 2.0 * np.pi * np.linspace(0.23, 0.91, 8)
    x = np.zeros(12)
    for k in range(300):
        command = 0.6 * np.sin(frequencies * k * DT + np.arange(8))
        estimator.update(k * DT, x, command)
        x = rk4_step(
            lambda state, c=command: vehicle.rhs(state, vehicle.scale * (vehicle.effectiveness @ c)), x, DT
        )
    before = 1.0 - estimator._floor * np.diag(estimator._inverse)
    estimator.restart([4], np.full(8, 0.7))
    after = 1.0 - estimator._floor * np.diag(estimator._inverse)
    assert before[4] > 0.9 and after[4] == pytest.approx(0.0, abs=1e-12)
    np.testing.assert_array_equal(estimator.parameters[np.arange(8) != 4], 0.7)
    assert estimator.parameters[4] != 0.7
    assert np.all(after[np.arange(8) != 4] >= before[np.arange(8) != 4] - 1e-12)


def test_bad_restarts_raise_clear_value_errors():
    estimator = ThrusterFaultEstimator(ODIN_RHS, ODIN.effectiveness, ODIN.force_scale, DEFAULTS)
    with pytest.raises(ValueError, match="parameters must be finite with shape"):
        estimator.restart([0], np.ones(3))
    with pytest.raises(ValueError, match="thrusters must be columns of B"):
        estimator.restart([4], np.ones(4))
