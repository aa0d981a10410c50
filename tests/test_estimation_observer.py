"""The EKF of estimation.observer on Odin (Eq. 1) and on a synthetic 12-state linear model.

Conditions (the tests' choices): prediction at dt = 10 ms (100 Hz), measurements of [eta; nu] at 10 Hz,
delay 0 or 50 ms; 'lab-tank' noise: position 1 cm, heading 0.2 deg, velocity 1 cm/s, yaw rate 0.2 deg/s
(a motion-capture system and a DVL / gyro). Odin runs open loop under a known thrust sequence: a mean
surge command plus sinusoids of 0.31, 0.47, 0.73 and 0.59 Hz on the four thrusters. The filter predicts
with the exact model and the known input, so every remaining error comes from noise. Process noise:
q_nu = (0.02 m/s^2, 0.02 m/s^2, 0.03 rad/s^2) per sqrt(s), white generalised forces of 3.75 N and
0.24 N m per sqrt(Hz) on Odin; q_eta = 1 mm per sqrt(s) (numerical slack only).
"""

from __future__ import annotations

import ast
from dataclasses import replace
from functools import cache, partial
from pathlib import Path

import numpy as np
import pytest

from estimation.observer import ExtendedKalmanFilter, ObserverSettings, numerical_jacobian
from plant.dynamics import generalised_force, rhs
from plant.parameters import ODIN
from plant.sensors import POSE, VELOCITY, Measurement, Sensor, SensorSuite
from plant.vehicle import Plant

DT = 0.01
POSITION_STD = (0.01, 0.01, float(np.radians(0.2)))
VELOCITY_STD = (0.01, 0.01, float(np.radians(0.2)))
ODIN_RHS = partial(rhs, p=ODIN)
ODIN_NAMES = ("x", "y", "psi", "u", "v", "r")
FREQUENCIES = 2.0 * np.pi * np.array([0.31, 0.47, 0.73, 0.59])
PHASES = np.array([0.0, 1.0, 2.0, 3.0])
SURGE = np.linalg.pinv(ODIN.effectiveness) @ np.array([0.1, 0.0, 0.0])
INITIAL_ERROR = np.array([0.05, -0.05, 0.03, 0.0, 0.0, 0.0])
SETTLE = 2.0  # s excluded from the error statistics (the initial error decays)


def settings(max_delay: float = 0.0, dofs: int = 3, **changes) -> ObserverSettings:
    values = {
        "acceleration_noise": (0.02, 0.02, 0.03),
        "position_noise": (1e-3,) * 3,
        "initial_position_std": (0.1,) * 3,
        "initial_velocity_std": (0.1,) * 3,
        "dt": DT,
        "max_delay": max_delay,
        "angles": (2,),
    }
    values.update(changes)
    return ObserverSettings(**values)


def thrust(t: float) -> np.ndarray:
    return np.clip(SURGE + 0.5 * np.sin(FREQUENCIES * t + PHASES), -1.0, 1.0)


@cache
def odin_run(
    delay: float, seed: int, stamp_at_arrival: bool = False, duration: float = 20.0, relinearise: bool = False
):
    """(true states, estimates, raw measurement errors) of an open-loop Odin run; arrays per step."""
    plant = Plant(ODIN, dt=DT)
    sensors = SensorSuite(
        (Sensor("nav", ODIN_NAMES, POSITION_STD + VELOCITY_STD, 0.1, delay),), ODIN_NAMES, DT, seed
    )
    ekf = ExtendedKalmanFilter(ODIN_RHS, settings(delay, relinearise=relinearise), INITIAL_ERROR)
    x = np.zeros(6)
    truth, estimates, raw, history = [], [], [], {}
    for k in range(round(duration / DT)):
        history[k] = x
        readings = sensors.readings(k, x)
        raw += [m.values - history[round(m.time / DT)] for m in readings]
        if stamp_at_arrival:
            readings = tuple(Measurement(k * DT, m.indices, m.values, m.std, m.sensor) for m in readings)
        truth.append(x)
        estimates.append(ekf.correct(readings).state)
        force = generalised_force(thrust(k * DT), np.ones(4), ODIN)
        ekf.predict(force)
        x = plant.step(x, thrust(k * DT), np.ones(4))
    return np.array(truth), np.array(estimates), np.array(raw)


def rms(errors: np.ndarray) -> np.ndarray:
    return np.sqrt(np.mean(errors**2, axis=0))


@pytest.mark.parametrize("delay", [0.0, 0.05])
def test_ekf_error_is_below_the_raw_measurement_noise(delay):
    truth, estimates, raw = odin_run(delay, seed=1)
    start = round(SETTLE / DT)
    estimate_rms = rms(estimates[start:] - truth[start:])
    raw_rms = rms(raw)
    # measured (seed 1): x, y ~3 mm of 10 mm; psi ~0.10 of 0.2 deg; u, v ~5 mm/s of 10; r ~0.18 of 0.2 deg/s
    assert np.all(estimate_rms < raw_rms), (estimate_rms, raw_rms)
    assert np.all(estimate_rms[[0, 1, 3, 4]] < 0.7 * raw_rms[[0, 1, 3, 4]]), (estimate_rms, raw_rms)


@pytest.mark.parametrize(("relinearise", "tolerance"), [(True, 1e-12), (False, 1e-5)])
def test_late_measurements_give_the_on_time_filters_estimate(relinearise, tolerance):
    """Recalculation: once a 50 ms late reading is in, the estimate is the on-time filter's; exactly when
    the Jacobians are re-evaluated, within 1e-5 (measured 7.2e-6) when each step's Phi is kept."""
    _, on_time, _ = odin_run(0.0, seed=1, relinearise=relinearise)
    _, late, _ = odin_run(0.05, seed=1, relinearise=relinearise)
    k = np.arange(len(on_time))
    same_information = k % 10 >= 5  # both have every reading stamped <= the last sampling instant
    np.testing.assert_allclose(late[same_information], on_time[same_information], rtol=0, atol=tolerance)
    assert not np.allclose(late[~same_information], on_time[~same_information])


def test_a_filter_that_ignores_the_delay_is_worse():
    truth, recalculated, _ = odin_run(0.05, seed=1)
    _, naive, _ = odin_run(0.05, seed=1, stamp_at_arrival=True)
    start = round(SETTLE / DT)
    good, bad = rms(recalculated[start:] - truth[start:]), rms(naive[start:] - truth[start:])
    assert np.all(bad[:2] > 2.0 * good[:2]), (good, bad)


def test_equal_seeds_give_identical_estimates():
    _, first, _ = odin_run(0.05, seed=7, duration=3.0)
    odin_run.cache_clear()
    _, again, _ = odin_run(0.05, seed=7, duration=3.0)
    _, other, _ = odin_run(0.05, seed=8, duration=3.0)
    assert np.array_equal(first, again)
    assert not np.allclose(first, other)


def test_heading_innovations_are_wrapped():
    ekf = ExtendedKalmanFilter(ODIN_RHS, settings(), np.array([0.0, 0.0, np.pi - 0.01, 0.0, 0.0, 0.0]))
    twin = ExtendedKalmanFilter(ODIN_RHS, settings(), np.array([0.0, 0.0, np.pi - 0.01, 0.0, 0.0, 0.0]))
    eta = np.array([0.0, 0.0, -np.pi + 0.01])
    wrapped = ekf.correct([Measurement.of_state(0.0, eta=eta, eta_std=POSITION_STD)])
    shifted = eta + np.array([0.0, 0.0, 2.0 * np.pi])
    unwrapped = twin.correct([Measurement.of_state(0.0, eta=shifted, eta_std=POSITION_STD)])
    np.testing.assert_allclose(wrapped.state, unwrapped.state, atol=1e-12)
    assert np.pi - 0.01 < wrapped.state[2] < np.pi + 0.02  # moved towards pi + 0.01, not across the circle


def test_position_only_and_velocity_only_readings_reduce_only_their_own_uncertainty_first():
    ekf = ExtendedKalmanFilter(ODIN_RHS, settings(), np.zeros(6))
    prior = ekf.estimate.std
    after = ekf.correct([Measurement.of_state(0.0, eta=np.zeros(3), eta_std=POSITION_STD)]).std
    assert np.all(after[:3] < 0.2 * prior[:3])
    np.testing.assert_allclose(after[3:], prior[3:])
    after_nu = ekf.correct([Measurement.of_state(0.0, nu=np.zeros(3), nu_std=VELOCITY_STD)]).std
    assert np.all(after_nu[3:] < 0.2 * prior[3:])


class LinearVehicle:
    """A synthetic 6-DOF vehicle: eta' = nu, M nu' = tau - D nu (12 states, no rotation)."""

    def __init__(self) -> None:
        self.mass = np.array([30.0, 40.0, 50.0, 2.0, 3.0, 4.0])
        self.damping = np.array([20.0, 25.0, 30.0, 1.0, 1.5, 2.0])
        self.a = np.block(
            [[np.zeros((6, 6)), np.eye(6)], [np.zeros((6, 6)), np.diag(-self.damping / self.mass)]]
        )

    def rhs(self, state: np.ndarray, tau: np.ndarray) -> np.ndarray:
        return np.concatenate([state[6:], (tau - self.damping * state[6:]) / self.mass])

    def jacobian(self, state: np.ndarray, tau: np.ndarray) -> np.ndarray:
        return self.a

    def force(self, t: float) -> np.ndarray:
        return np.array([5.0, -4.0, 3.0, 0.2, -0.3, 0.25]) * np.sin(np.arange(1, 7) * 0.7 * t)


def test_twelve_state_linear_model_with_supplied_and_numerical_jacobians():
    vehicle = LinearVehicle()
    std = (0.01,) * 3 + (0.005,) * 3 + (0.01,) * 3 + (0.005,) * 3
    config = ObserverSettings(
        acceleration_noise=(0.02,) * 6,
        position_noise=(1e-3,) * 6,
        initial_position_std=(0.1,) * 6,
        initial_velocity_std=(0.1,) * 6,
        dt=DT,
        max_delay=0.03,
        angles=(3, 4, 5),
    )
    np.testing.assert_allclose(numerical_jacobian(vehicle.rhs, np.ones(12), np.ones(6)), vehicle.a, atol=1e-8)
    sensors = SensorSuite((Sensor("nav", POSE + VELOCITY, std, 0.1, 0.03),), POSE + VELOCITY, DT, seed=3)
    analytic = ExtendedKalmanFilter(vehicle.rhs, config, np.zeros(12), jacobian=vehicle.jacobian)
    numeric = ExtendedKalmanFilter(vehicle.rhs, config, np.zeros(12))
    x = np.full(12, 0.02)
    errors, differences = [], []
    for k in range(1000):
        readings = sensors.readings(k, x)
        estimate = analytic.correct(readings).state
        differences.append(estimate - numeric.correct(readings).state)
        errors.append(estimate - x)
        tau = vehicle.force(k * DT)
        analytic.predict(tau)
        numeric.predict(tau)
        x = x + DT * vehicle.rhs(x + 0.5 * DT * vehicle.rhs(x, tau), tau)  # midpoint, not the filter's RK4
    assert np.max(np.abs(differences)) < 1e-6
    assert np.all(rms(np.array(errors[200:])) < std), rms(np.array(errors[200:]))


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"initial_position_std": (0.01, -0.01, 0.01)}, "initial_position_std must be positive"),
        ({"initial_velocity_std": (0.01, 0.01)}, "initial_velocity_std must be 3 finite values"),
        ({"biases": (("gyro", 6),)}, "biases must be distinct"),
        (
            {"biases": (("gyro", 5),), "bias_walk": (0.1,), "initial_bias_std": ()},
            "initial_bias_std must be 1",
        ),
        ({"gate": 0.0}, "gate must lie in"),
        ({"acceleration_noise": (0.02, np.nan, 0.03)}, "acceleration_noise must be 3 finite"),
        ({"position_noise": (-1e-3, 0.0, 0.0)}, "position_noise must be non-negative"),
        ({"dt": 0.0}, "dt must be positive"),
        ({"max_delay": 0.055}, "whole multiple of dt"),
        ({"max_delay": -0.01}, "max_delay must be non-negative"),
        ({"angles": (3,)}, "angles must be distinct indices"),
        ({"acceleration_noise": (), "position_noise": ()}, "one value per DOF"),
    ],
)
def test_bad_settings_raise_clear_value_errors(changes, message):
    with pytest.raises(ValueError, match=message):
        settings(**changes)


def test_bad_inputs_raise_clear_value_errors():
    with pytest.raises(ValueError, match="initial_state must be 6 finite"):
        ExtendedKalmanFilter(ODIN_RHS, settings(), np.zeros(5))
    ekf = ExtendedKalmanFilter(ODIN_RHS, settings(max_delay=0.02), np.zeros(6))
    for _ in range(5):
        ekf.predict(np.zeros(3))
    for time, message in (
        (0.02, "older than max_delay"),
        (0.06, "after the filter's"),
        (0.035, "not on the dt"),
    ):
        with pytest.raises(ValueError, match=message):
            ekf.correct([Measurement.of_state(time, eta=np.zeros(3))])
    with pytest.raises(ValueError, match="indices"):
        ekf.correct([Measurement(0.04, (6,), [0.0], [1.0])])


def test_estimation_imports_nothing_above_it():
    """Architecture: estimation may use plant; it never imports closedloop, controllers or allocators."""
    forbidden = {"closedloop", "controllers", "allocators", "benchmarks", "auv_alloc"}
    for path in (Path(__file__).resolve().parents[1] / "estimation").rglob("*.py"):
        tree = ast.parse(path.read_text())
        imported = {
            alias.name.split(".")[0]
            for node in ast.walk(tree)
            if isinstance(node, ast.Import)
            for alias in node.names
        }
        imported |= {
            node.module.split(".")[0]
            for node in ast.walk(tree)
            if isinstance(node, ast.ImportFrom) and node.module and node.level == 0
        }
        assert not imported & forbidden, (path.name, imported & forbidden)


def odin_suite_run(
    sensors: tuple[Sensor, ...], config: ObserverSettings, seed: int = 1, duration: float = 20.0
):
    """(true states, estimates, final bias estimate, the suite) of an open-loop Odin run on ``sensors``."""
    plant = Plant(ODIN, dt=DT)
    suite = SensorSuite(sensors, ODIN_NAMES, DT, seed)
    ekf = ExtendedKalmanFilter(ODIN_RHS, config, INITIAL_ERROR)
    x = np.zeros(6)
    truth, estimates = [], []
    for k in range(round(duration / DT)):
        truth.append(x)
        estimates.append(ekf.correct(suite.readings(k, x)).state)
        ekf.predict(generalised_force(thrust(k * DT), np.ones(4), ODIN))
        x = plant.step(x, thrust(k * DT), np.ones(4))
    return np.array(truth), np.array(estimates), ekf.estimate.bias, suite


OUTLIERS = Sensor("nav", ODIN_NAMES, POSITION_STD + VELOCITY_STD, 0.1, 0.0, outlier=0.05, outlier_scale=30.0)


def test_the_chi_square_gate_rejects_outliers_that_would_otherwise_pull_the_estimate():
    """5 % of readings at 30 sigma: gated at p = 0.9999 the position error stays near the clean run's;
    ungated it is several times larger (measured, seed 1: about 3 mm gated, 6 mm clean-run-like bound)."""
    truth, gated, _, _ = odin_suite_run((OUTLIERS,), settings(), seed=1)
    _, open_gate, _, _ = odin_suite_run((OUTLIERS,), settings(gate=1.0), seed=1)
    _, clean, _, _ = odin_suite_run((replace(OUTLIERS, outlier=0.0),), settings(), seed=1)
    start = round(SETTLE / DT)
    good, bad, base = (rms(e[start:] - truth[start:]) for e in (gated, open_gate, clean))
    assert np.all(good[:2] < 1.5 * base[:2]), (good, base)
    assert np.all(bad[:2] > 2.0 * good[:2]), (good, bad)


def test_a_sensor_rejected_max_rejections_times_in_a_row_is_accepted_next():
    ekf = ExtendedKalmanFilter(ODIN_RHS, settings(max_rejections=3), np.zeros(6))
    far = Measurement.of_state(0.0, eta=np.array([5.0, 0.0, 0.0]), eta_std=POSITION_STD, sensor="usbl")
    for expected in (1, 2, 3):
        ekf.correct([far])
        assert ekf.rejections["usbl"] == expected
        np.testing.assert_array_equal(ekf.estimate.state, np.zeros(6))
    moved = ekf.correct([far]).state
    assert ekf.rejections["usbl"] == 0 and moved[0] > 4.0


def test_a_gyro_bias_is_estimated_from_the_heading_readings():
    """A 0.5 deg/s turn-on bias on the yaw rate, heading read at 10 Hz: the bias state converges to it
    within 0.05 deg/s in 20 s, and the yaw-rate estimate is unbiased (mean error below 0.05 deg/s)."""
    gyro = Sensor("gyro", ("r",), (np.radians(0.05),), DT, bias_std=(np.radians(0.5),))
    pose = Sensor("pose", ("x", "y", "psi"), POSITION_STD, 0.1)
    config = settings(
        biases=(("gyro", 5),), bias_walk=(np.radians(0.001),), initial_bias_std=(np.radians(0.5),)
    )
    truth, estimates, bias, suite = odin_suite_run((gyro, pose), config, seed=2)
    true_bias = suite.bias("gyro")[0]
    assert abs(true_bias) > np.radians(0.1)  # the draw gave a bias worth estimating
    assert abs(bias[0] - true_bias) < np.radians(0.05), (np.degrees(bias[0]), np.degrees(true_bias))
    late = round(10.0 / DT)
    assert abs(np.mean(estimates[late:, 5] - truth[late:, 5])) < np.radians(0.05)


def test_dropouts_leave_the_filter_predicting_through_the_gaps():
    lossy = replace(OUTLIERS, outlier=0.0, dropout=0.5)
    truth, estimates, _, _ = odin_suite_run((lossy,), settings(), seed=4)
    start = round(SETTLE / DT)
    error = rms(estimates[start:] - truth[start:])
    assert np.all(error < np.array(POSITION_STD + VELOCITY_STD)), error


def test_the_compiled_correction_and_prediction_cores_equal_their_numpy_source():
    """The EKF's numeric cores run compiled by numba when it is installed; the same source, uncompiled,
    is what runs without it: the two agree to rounding on random readings and covariances."""
    from estimation import observer

    if not hasattr(observer._corrected, "py_func"):
        pytest.skip("numba is not installed: only the numpy source runs")
    rng = np.random.default_rng(7)
    for size, rows in ((17, 6), (17, 3), (9, 1)):
        a = rng.standard_normal((size, size))
        p = a @ a.T + np.eye(size)
        x = rng.standard_normal(size)
        h = np.zeros((rows, size))
        h[np.arange(rows), rng.choice(size, rows, replace=False)] = 1.0
        values, variance = rng.standard_normal(rows) * 4.0, rng.uniform(0.01, 1.0, rows)
        wrapped = rng.random(rows) < 0.5
        for got, want in zip(
            observer._corrected(x, p, h, values, variance, wrapped),
            observer._corrected.py_func(x, p, h, values, variance, wrapped),
            strict=True,
        ):
            np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)
        phi = np.eye(size) + 0.01 * rng.standard_normal((size, size))
        process = rng.uniform(0.0, 1e-4, size)
        np.testing.assert_allclose(
            observer._propagated_covariance(phi, p, process),
            observer._propagated_covariance.py_func(phi, p, process),
            rtol=1e-12,
            atol=1e-12,
        )


def test_an_estimate_keeps_its_values_while_the_filter_runs_on_and_cannot_be_written():
    # estimates are read-only views of the filter's x and P, which it never writes in place
    ekf = ExtendedKalmanFilter(ODIN_RHS, settings(max_delay=0.05), INITIAL_ERROR.copy())
    first = ekf.correct([Measurement.of_state(0.0, eta=np.zeros(3), eta_std=POSITION_STD)])
    kept = [first.state.copy(), first.covariance.copy(), first.bias.copy()]
    for k in range(1, 20):
        ekf.predict(generalised_force(thrust(k * DT), np.ones(4), ODIN))
        late = Measurement.of_state((k - 3) * DT if k >= 3 else 0.0, nu=np.zeros(3), nu_std=VELOCITY_STD)
        ekf.correct([late])  # late readings re-run the history from an earlier prior
    for array, value in zip((first.state, first.covariance, first.bias), kept, strict=True):
        np.testing.assert_array_equal(array, value)
        with pytest.raises(ValueError, match="read-only"):
            array[...] = 0.0
    assert not np.array_equal(ekf.estimate.state, first.state)
