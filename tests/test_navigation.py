"""closedloop.navigation: the EKF on the presets' sensor suites converges on Odin and on the Heavy.

Error bounds: each is about 1.5 times the largest value measured on seeds 1-3 (errors of the state the
controller saw, RMS over t >= 5 s), stated beside it; where a sensor reads the quantity, the bound is
also checked against that sensor's own noise, the independent reference. Odin runs the circle (30 s);
the Heavy runs the helix for 20 s with the preset's sensors and thrusters but still water, because
the 6-DOF loop does not take water yet (its refusal is pinned in tests/test_conditions.py).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from closedloop import Conditions, conditions, simulate
from closedloop.navigation import TUNING, Observed, TrueState, Tuning, navigation
from estimation import numerical_jacobian
from plant import dynamics, rigid_body, vehicles
from plant.parameters import ODIN as ODIN_PARAMETERS
from plant.vehicles import BLUEROV2_HEAVY

ODIN = ("x", "y", "psi", "u", "v", "r")
HEAVY = ("x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r")


def errors(run, names) -> dict[str, float]:
    late = run["t"] >= 5.0
    return {n: math.sqrt(float(np.mean((run[f"{n}_hat"] - run[n])[late] ** 2))) for n in names}


#: measured maxima over seeds 1-3 in the comments; the bounds are about 1.5 times them
ODIN_BOUNDS = {
    # x, y 3.0 mm; psi 0.60 mrad; u, v 6.2 mm/s; r 0.81 mrad/s
    "lab-tank": dict(x=0.0045, y=0.0045, psi=0.0009, u=0.0095, v=0.0095, r=0.0012),
    # x 0.19 m (along the unmodelled current), y 0.071 m; psi 2.3 mrad; u 0.080, v 0.044 m/s; r 1.7 mrad/s
    "harbour": dict(x=0.3, y=0.11, psi=0.0035, u=0.12, v=0.066, r=0.0026),
}
HEAVY_BOUNDS = {
    # x, y 3.7 mm, z 1.5 mm; angles 0.58 mrad; u 5.6, v 11.4, w 6.6 mm/s; rates 0.89 mrad/s (30 s runs)
    "lab-tank": dict(
        x=0.0055,
        y=0.0055,
        z=0.0023,
        phi=0.0009,
        theta=0.0009,
        psi=0.0009,
        u=0.0085,
        v=0.017,
        w=0.01,
        p=0.0014,
        q=0.0014,
        r=0.0014,
    ),
    # x 0.14, y 0.047 m, z 1.5 mm; roll, pitch 0.87 mrad, yaw 1.9 mrad; u 7.2, v 13, w 6.5 mm/s; rates 0.91
    "harbour": dict(
        x=0.21,
        y=0.07,
        z=0.0023,
        phi=0.0013,
        theta=0.0013,
        psi=0.0029,
        u=0.011,
        v=0.02,
        w=0.01,
        p=0.0014,
        q=0.0014,
        r=0.0014,
    ),
}


def sensor_noise(preset: Conditions) -> dict[str, float]:
    """The smallest per-reading noise with which some sensor of ``preset`` reads each quantity."""
    noise: dict[str, float] = {}
    for sensor in preset.sensors:
        for quantity, sigma in zip(sensor.measures, sensor.noise, strict=True):
            noise[quantity] = min(sigma, noise.get(quantity, math.inf))
    return noise


@pytest.mark.parametrize("preset", ["lab-tank", "harbour"])
def test_the_ekf_converges_on_odin_under_the_preset(preset):
    run = simulate("circle", allocator="linf", conditions=preset, seed=2)
    measured = errors(run, ODIN)
    for name, bound in ODIN_BOUNDS[preset].items():
        assert measured[name] < bound, (name, measured[name])
    raw = sensor_noise(conditions.get(preset))
    for name in ("x", "y", "psi"):  # read directly: the filter beats the raw reading
        assert measured[name] < raw[name], name


@pytest.mark.parametrize("preset", ["lab-tank", "harbour"])
def test_the_ekf_converges_on_the_heavy_with_the_presets_sensors(preset):
    suite = conditions.get(preset).in_still_water()
    run = simulate("helix", allocator="linf", conditions=suite, seed=2, duration=20.0)
    measured = errors(run, HEAVY)
    for name, bound in HEAVY_BOUNDS[preset].items():
        assert measured[name] < bound, (name, measured[name])
    raw = sensor_noise(suite)
    for name in ("x", "y", "phi", "theta", "psi", "u", "v", "w"):
        if name in raw:
            assert measured[name] < raw[name], name


def test_the_gyro_bias_of_the_lab_tank_is_learnt_on_the_heavy():
    """The filter's yaw-rate error is far below the gyro's 0.1 deg/s turn-on bias, which it estimates."""
    run = simulate(
        "helix", allocator="linf", conditions=conditions.LAB_TANK.in_still_water(), seed=3, duration=20.0
    )
    late = run["t"] >= 10.0
    mean_error = abs(float(np.mean((run["r_hat"] - run["r"])[late])))
    assert mean_error < 0.2 * conditions.GYRO_BIAS


def test_nothing_sensed_is_the_true_state_and_a_suite_makes_an_observer():
    assert isinstance(navigation(conditions.IDEAL, lambda x, t: x, np.zeros(6), 0.01, (2,), 0), TrueState)
    observed = navigation(conditions.HARBOUR, lambda x, t: 0 * x, np.zeros(6), 0.01, (2,), None)
    assert isinstance(observed, Observed)
    assert observed.filter.settings.max_delay == pytest.approx(0.3)  # the USBL's
    assert observed.filter.settings.biases == (("ahrs", 5),)  # Odin's yaw rate of the AHRS
    custom = Observed(
        conditions.LAB_TANK, lambda x, t: 0 * x, np.zeros(12), 0.01, (3, 4, 5), 0, tuning=Tuning((1.0, 2.0))
    )
    assert custom.filter.settings.acceleration_noise == (1.0, 1.0, 1.0, 2.0, 2.0, 2.0)
    assert set(TUNING) == {"odin", "bluerov2-heavy"}


def test_the_casadi_jacobian_of_the_heavy_matches_central_differences():
    state = np.array([0.3, -0.2, 1.0, 0.1, -0.05, 0.7, 0.4, -0.1, 0.05, 0.02, -0.03, 0.1])
    tau = np.array([10.0, -4.0, 6.0, 0.5, -0.3, 1.0])
    expected = numerical_jacobian(lambda x, t: rigid_body.rhs(x, t, BLUEROV2_HEAVY), state, tau)
    np.testing.assert_allclose(vehicles.get("bluerov2-heavy").jacobian(state, tau), expected, atol=1e-7)


def test_the_jacobian_of_odin_is_eq1s_analytic_one():
    state, tau = np.array([0.3, -1.0, 0.7, 0.4, -0.2, 0.3]), np.array([10.0, -3.0, 1.0])
    expected = numerical_jacobian(lambda x, t: dynamics.rhs(x, t, ODIN_PARAMETERS), state, tau)
    np.testing.assert_allclose(vehicles.get("odin").jacobian(state, tau), expected, atol=1e-8)


def test_without_casadi_the_heavys_jacobian_falls_back_to_forward_differences(monkeypatch):
    state, tau = np.full(12, 0.1), np.array([10.0, -4.0, 6.0, 0.5, -0.3, 1.0])
    heavy = vehicles.get("bluerov2-heavy")
    exact = heavy.jacobian(state, tau)
    monkeypatch.setattr(rigid_body, "casadi_jacobian", lambda parameters: None)
    np.testing.assert_allclose(heavy.jacobian(state, tau), exact, atol=1e-6)


#: The harbour's sensors in a constant 0.3 m/s current, the plant's drag linear (as the model's).
CONSTANT_CURRENT = Conditions(
    "harbour sensing, constant current",
    sensors=conditions.HARBOUR.sensors,
    current=(0.3, 0.0),
    thruster_time_constant=conditions.HARBOUR.thruster_time_constant,
    thruster_rate_limit=conditions.HARBOUR.thruster_rate_limit,
)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_filter_learns_a_constant_current_from_the_dvl_and_the_thrust_model(seed):
    """Measured on seeds 0-4 (20 s): within 3 cm/s of the truth after 2.4 s at the latest, and at most
    1.9 cm/s off from 10 s on; the bound is 3 cm/s from 10 s on, against a 0.3 m/s current."""
    run = simulate("station-keeping", conditions=CONSTANT_CURRENT, seed=seed, duration=20.0)
    off = np.hypot(run["current_x_hat"] - run["current_x"], run["current_y_hat"] - run["current_y"])
    np.testing.assert_allclose(run["current_x"], 0.3)
    assert off[run["t"] >= 10.0].max() < 0.03


def test_station_keeping_in_the_harbours_current_is_decimetres_not_metres():
    """Before the filter had a current state it read the thrust holding against the current as an
    acceleration: 211 cm RMS over the last 20 s on this seed (163-345 cm on seeds 0-4); with it 9.9 cm
    (6.1-19.8 cm on seeds 0-4, ``harbour``, linf, Heavy, dt = 0.01 s)."""
    run = simulate("station-keeping", conditions="harbour", seed=1)
    late = run["t"] >= run["t"].iloc[-1] - 20.0 + 1e-9
    assert math.sqrt(float(np.mean(run["e_pos"][late] ** 2))) < 0.3
    assert {"current_x_hat", "current_y_hat"} <= set(run.columns)


def test_without_a_velocity_over_ground_sensor_the_filter_keeps_the_still_water_model():
    from closedloop.compiled import CompiledModel

    heavy = vehicles.get("bluerov2-heavy")
    in_current = CompiledModel(heavy, 0.01, current=True)
    for preset, parameters in ((conditions.LAB_TANK, 0), (conditions.HARBOUR, 2)):
        observed = Observed(preset, heavy.rhs, np.zeros(12), 0.01, (3, 4, 5), 0, in_current=in_current)
        assert observed.filter.settings.parameters == parameters
