"""plant.sensors: each sensor of a suite at its own rate and delay, with noise, bias walk, dropouts, outliers.

Statistical tolerances: a mean is checked within 4 standard errors, a standard deviation within
4 / sqrt(2 n) relative (the standard error of a sample std for Gaussian data), a rate within 4 binomial
standard errors; each holds by chance with probability above 0.9999, and the seeds are fixed.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from plant.sensors import POSE, VELOCITY, Measurement, Sensor, SensorSuite

DT = 0.01
NAMES = POSE + VELOCITY  # the 6-DOF state
ODIN = ("x", "y", "psi", "u", "v", "r")


def arrivals(suite: SensorSuite, steps: int, state=None) -> list[tuple[int, Measurement]]:
    truth = np.zeros(suite.size) if state is None else state
    return [(k, m) for k in range(steps) for m in suite.readings(k, truth)]


def test_each_sensor_arrives_at_its_own_rate_and_late_by_its_own_whole_number_of_steps():
    fast = Sensor("fast", ("p", "q", "r"), (0.01,) * 3, period=0.01)
    slow = Sensor("slow", ("x", "y"), (0.1, 0.1), period=0.5, delay=0.3)
    medium = Sensor("medium", ("u", "v", "w"), (0.02,) * 3, period=0.2, delay=0.05)
    suite = SensorSuite((fast, slow, medium), NAMES, DT, seed=0)
    got = arrivals(suite, 200, state=np.arange(12.0))
    by_sensor = {name: [(k, m) for k, m in got if m.sensor == name] for name in ("fast", "slow", "medium")}
    assert [k for k, _ in by_sensor["fast"]] == list(range(200))
    assert [k for k, _ in by_sensor["slow"]] == [30, 80, 130, 180]
    assert [k for k, _ in by_sensor["medium"]] == [5, 25, 45, 65, 85, 105, 125, 145, 165, 185]
    for name, delay in (("fast", 0), ("slow", 30), ("medium", 5)):
        assert all(round(m.time / DT) == k - delay for k, m in by_sensor[name]), name
    assert by_sensor["slow"][0][1].indices == (0, 1)
    assert by_sensor["medium"][0][1].indices == (6, 7, 8)
    assert suite.max_delay == pytest.approx(0.3)


def test_a_reading_carries_the_state_at_sampling_not_at_arrival():
    late = Sensor("late", ("x",), (1e-6,), period=0.1, delay=0.05)
    suite = SensorSuite((late,), NAMES, DT, seed=0)
    for k in range(40):
        for m in suite.readings(k, np.full(12, float(k))):
            assert m.values[0] == pytest.approx(k - 5, abs=1e-4)
            assert m.time == pytest.approx((k - 5) * DT)


def test_noise_has_the_stated_standard_deviation_and_zero_mean():
    noise = (0.05, 0.01, 0.002)
    sensor = Sensor("s", ("x", "psi", "r"), noise, period=DT)
    suite = SensorSuite((sensor,), NAMES, DT, seed=4)
    values = np.array([m.values for _, m in arrivals(suite, 20000)])
    n = len(values)
    np.testing.assert_array_less(np.abs(values.mean(axis=0)), 4.0 * np.array(noise) / math.sqrt(n))
    ratio = values.std(axis=0, ddof=1) / np.array(noise)
    np.testing.assert_array_less(np.abs(ratio - 1.0), 4.0 / math.sqrt(2 * n))
    np.testing.assert_array_equal(values.shape, (20000, 3))


def test_the_bias_random_walk_grows_its_variance_linearly_in_time():
    """Var b(t) = q^2 t for a walk of intensity q from zero: over 400 independent suites, at 1, 4 and 9 s."""
    q = 0.3
    sensor = Sensor("gyro", ("r",), (1e-9,), period=0.1, bias_walk=(q,))
    finals = {1.0: [], 4.0: [], 9.0: []}
    for seed in range(400):
        suite = SensorSuite((sensor,), ODIN, DT, seed=seed)
        for _, m in arrivals(suite, 901):
            if round(m.time, 6) in finals:
                finals[round(m.time, 6)].append(m.values[0])
    for t, values in finals.items():
        # the walk takes its first step at the t = 0 sample, so at time t it has made t / period + 1 steps
        expected = q**2 * (t + 0.1)
        assert np.var(values) == pytest.approx(expected, rel=4.0 / math.sqrt(2 * 400)), t


def test_the_turn_on_bias_is_constant_without_a_walk_and_is_what_the_readings_carry():
    sensor = Sensor("gyro", ("p", "q", "r"), (1e-9,) * 3, period=DT, bias_std=(0.01, 0.02, 0.03))
    suite = SensorSuite((sensor,), NAMES, DT, seed=9)
    bias = suite.bias("gyro")
    values = np.array([m.values for _, m in arrivals(suite, 50)])
    np.testing.assert_allclose(values, np.tile(bias, (50, 1)), atol=1e-7)
    assert np.all(bias != 0.0)


def test_dropouts_and_outliers_come_at_their_stated_rates():
    dropout, outlier = 0.1, 0.05
    sensor = Sensor("usbl", ("x",), (1.0,), period=DT, dropout=dropout, outlier=outlier, outlier_scale=20.0)
    suite = SensorSuite((sensor,), NAMES, DT, seed=3)
    n = 40000
    values = np.array([m.values[0] for _, m in arrivals(suite, n)])
    lost = 1.0 - values.size / n
    assert lost == pytest.approx(dropout, abs=4.0 * math.sqrt(dropout * (1 - dropout) / n))
    # |z| > 6 sigma is an outlier of 20 sigma with probability 0.77 and a good reading with 2e-9
    wild = np.mean(np.abs(values) > 6.0)
    share = outlier * math.erfc(6.0 / 20.0 / math.sqrt(2.0))
    assert wild == pytest.approx(share, abs=4.0 * math.sqrt(share / values.size))


def test_components_a_vehicle_lacks_are_dropped_and_a_sensor_reading_none_is_left_out():
    ahrs = Sensor("ahrs", ("phi", "theta", "psi", "p", "q", "r"), (0.01,) * 6, period=DT)
    depth = Sensor("depth", ("z",), (0.002,), period=DT)
    suite = SensorSuite((ahrs, depth), ODIN, DT, seed=0)
    (reading,) = suite.readings(0, np.zeros(6))
    assert reading.sensor == "ahrs" and reading.indices == (2, 5)
    assert [s.name for s in suite.sensors] == ["ahrs"]


def test_equal_seeds_repeat_other_seeds_differ_and_none_is_unseeded():
    sensor = Sensor("s", ("x", "u"), (0.1, 0.1), period=DT, bias_walk=(0.01, 0.01))

    def draws(seed: int | None) -> np.ndarray:
        return np.array([m.values for _, m in arrivals(SensorSuite((sensor,), NAMES, DT, seed), 100)])

    assert np.array_equal(draws(7), draws(7))
    assert not np.array_equal(draws(7), draws(8))
    assert not np.array_equal(draws(None), draws(None))


def test_adding_a_sensor_does_not_change_the_noise_of_the_others():
    first = Sensor("a", ("x",), (0.1,), period=DT)
    second = Sensor("b", ("y",), (0.1,), period=DT)
    alone = [m.values[0] for _, m in arrivals(SensorSuite((first,), NAMES, DT, 5), 50)]
    both = [
        m.values[0] for _, m in arrivals(SensorSuite((first, second), NAMES, DT, 5), 50) if m.sensor == "a"
    ]
    assert alone == both


def test_bad_sensors_measurements_and_suites_are_refused_with_the_input_named():
    with pytest.raises(ValueError, match="measures"):
        Sensor("s", ("x", "speed"), (0.1, 0.1), period=0.1)
    with pytest.raises(ValueError, match="noise needs 2 finite"):
        Sensor("s", ("x", "y"), (0.1,), period=0.1)
    with pytest.raises(ValueError, match="noise must be positive"):
        Sensor("s", ("x",), (0.0,), period=0.1)
    with pytest.raises(ValueError, match="dropout"):
        Sensor("s", ("x",), (0.1,), period=0.1, dropout=1.0)
    with pytest.raises(ValueError, match="delay must be non-negative"):
        Sensor("s", ("x",), (0.1,), period=0.1, delay=-0.1)
    with pytest.raises(ValueError, match="whole multiple of dt"):
        SensorSuite((Sensor("s", ("x",), (0.1,), period=0.015),), NAMES, DT, 0)
    with pytest.raises(ValueError, match="distinct"):
        SensorSuite((Sensor("s", ("x",), (0.1,), period=0.1),) * 2, NAMES, DT, 0)
    with pytest.raises(ValueError, match="state must have shape"):
        SensorSuite((Sensor("s", ("x",), (0.1,), period=0.1),), NAMES, DT, 0).readings(0, np.zeros(4))
    reading = Measurement.of_state(0.1, eta=[1.0, 2.0, 3.0], eta_std=0.1)
    assert reading.indices == (0, 1, 2)
    with pytest.raises(ValueError, match="read-only"):
        reading.values[0] = 0.0
    with pytest.raises(ValueError, match="finite values"):
        Measurement.of_state(0.1, nu=[np.nan, 0.0, 0.0])
    with pytest.raises(ValueError, match="must be finite"):
        Measurement.of_state(np.inf, eta=[0.0])
    with pytest.raises(ValueError, match="needs eta, nu or both"):
        Measurement.of_state(0.0)
    with pytest.raises(ValueError, match="std must be positive"):
        Measurement(0.0, (0,), [1.0], [0.0])


def test_a_suites_readings_are_what_the_checking_constructor_would_build():
    # the suite builds its own readings without re-checking them; they must be the same Measurements
    ahrs = Sensor("ahrs", ("phi", "psi", "r"), (0.01, 0.03, 0.002), period=DT, bias_walk=(0.0, 0.0, 1e-3))
    usbl = Sensor("usbl", ("x", "y"), (0.6, 0.6), period=0.5, delay=0.3, outlier=0.3)
    suite = SensorSuite((ahrs, usbl), NAMES, DT, seed=6)
    got = arrivals(suite, 120, state=np.linspace(-1.0, 1.0, 12))
    assert {m.sensor for _, m in got} == {"ahrs", "usbl"}
    for _, reading in got:
        checked = Measurement(reading.time, reading.indices, reading.values, reading.std, reading.sensor)
        assert type(reading.time) is float and reading.indices == checked.indices
        assert all(type(i) is int for i in reading.indices)
        np.testing.assert_array_equal(reading.values, checked.values)
        np.testing.assert_array_equal(reading.std, checked.std)
        for array in (reading.values, reading.std):
            assert array.dtype == float and not array.flags.writeable


def test_a_non_finite_state_is_refused_when_a_sensor_reads_it():
    suite = SensorSuite((Sensor("gps", ("x", "y"), (0.1, 0.1), period=DT),), NAMES, DT, seed=0)
    state = np.zeros(12)
    state[1] = np.nan
    with pytest.raises(ValueError, match=r"Measurement\.values must be 2 finite values"):
        suite.readings(0, state)
