"""Thruster response (plant.thruster_dynamics) against closed forms, and the T200's published numbers.

Oracles: the first-order step response in closed form; von Benzon et al.'s transfer function, stepped by
scipy.signal (independent of the model's fit); Blue Robotics' kgf figures typed from the product page.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import signal

from plant.t200 import T200_16V, T200_16V_CONSERVATIVE, t200
from plant.thruster_dynamics import ThrusterModel, command_reach, deliver, respond

LAG_ONLY = ThrusterModel(forward_max=50.0, reverse_max=40.0, time_constant=0.1)


def test_the_lag_follows_the_first_order_step_response_exactly():
    # tau_m T' = c - T, T(0) = 0  ->  T(t) = c (1 - exp(-t / tau_m)), at every sample
    thrust = np.zeros(2)
    command = np.array([0.6, -0.5])
    for k in range(1, 51):
        thrust = respond(command, thrust, 0.01, LAG_ONLY)
        np.testing.assert_allclose(thrust, command * (1.0 - math.exp(-0.01 * k / 0.1)), rtol=1e-12)


def test_the_rate_limit_ramps_a_step_at_the_limit():
    fast = ThrusterModel(forward_max=50.0, reverse_max=40.0, rate_limit=10.0)  # 0.1 per 10 ms step
    thrust = np.zeros(1)
    seen = []
    for _ in range(12):
        thrust = respond(np.array([1.0]), thrust, 0.01, fast)
        seen.append(float(thrust[0]))
    np.testing.assert_allclose(seen, [0.1 * k for k in range(1, 11)] + [1.0, 1.0], atol=1e-12)


def test_commands_are_saturated_to_the_asymmetric_bounds():
    model = ThrusterModel(forward_max=50.0, reverse_max=40.0)
    np.testing.assert_allclose(
        respond(np.array([2.0, -2.0, 0.3]), np.zeros(3), 0.01, model), [1.0, -0.8, 0.3]
    )
    per_thruster = respond(np.array([2.0, -2.0]), np.zeros(2), 0.01, model, lower=np.array([-0.5, -0.1]))
    np.testing.assert_allclose(per_thruster, [1.0, -0.1])


def test_weights_scale_what_reaches_the_water_and_not_the_motor_state():
    weights = np.array([0.5, 0.0, 1.0])
    thrust = np.zeros(3)
    command = np.full(3, 0.8)
    for _ in range(400):  # 40 time constants: settled
        thrust, delivered = deliver(command, thrust, weights, 0.01, LAG_ONLY)
    np.testing.assert_allclose(thrust, command, rtol=1e-12)
    np.testing.assert_allclose(delivered, weights * command, rtol=1e-12)


def test_t200_at_16_volts_is_5_25_kgf_forward_and_4_1_kgf_reverse():
    assert T200_16V.forward_max == pytest.approx(5.25 * 9.80665)
    assert T200_16V.reverse_max == pytest.approx(4.1 * 9.80665)
    assert T200_16V.lower == pytest.approx(-4.1 / 5.25)
    assert T200_16V.upper == 1.0


@pytest.mark.parametrize(
    ("volts", "forward", "reverse"), [(12.0, 3.71, 2.92), (20.0, 6.7, 5.05), (14.0, 4.48, 3.51)]
)
def test_t200_limits_follow_the_supply_voltage(volts, forward, reverse):
    # 12 and 20 V: Blue Robotics' figures; 14 V: halfway between 12 and 16 V (the linear interpolation)
    model = t200(volts)
    assert model.forward_max == pytest.approx(forward * 9.80665)
    assert model.reverse_max == pytest.approx(reverse * 9.80665)
    with pytest.raises(ValueError, match="voltage"):
        t200(24.0)


def test_t200_default_lag_is_the_63_percent_time_of_von_benzons_identified_step_response():
    system = signal.TransferFunction([6136.0, 108700.0], [1.0, 89.0, 9258.0, 108700.0])
    times, response = signal.step(system, T=np.linspace(0.0, 0.3, 30001))
    reach = times[np.argmax(response >= 1.0 - math.exp(-1.0))]
    assert T200_16V.time_constant == pytest.approx(reach, abs=5e-4)
    # the identified response is four times faster than its slow pole alone, kept as the conservative option
    poles = np.roots([1.0, 89.0, 9258.0, 108700.0])
    slowest = np.min(np.abs(poles[np.isreal(poles)].real))
    assert T200_16V_CONSERVATIVE.time_constant == pytest.approx(1.0 / slowest, abs=1e-4)
    assert T200_16V_CONSERVATIVE.forward_max == T200_16V.forward_max


def test_a_command_first_shows_in_the_delivered_thrust_of_the_step_it_is_given_and_not_before():
    """No transport delay: a step commanded at k = 5 moves the delivered thrust at k = 5 by exactly
    1 - exp(-dt / tau) of the way (0.393 for the T200's 0.020 s at dt = 0.01 s; a 0.2 step stays under
    the rate limit), not at k = 4, not only at 6."""
    dt, tau = 0.01, T200_16V.time_constant
    motors = np.zeros(2)
    delivered = []
    for k in range(10):
        command = np.array([0.2, -0.2]) if k >= 5 else np.zeros(2)
        motors, out = deliver(command, motors, np.ones(2), dt, T200_16V)
        delivered.append(out.copy())
    delivered = np.array(delivered)
    np.testing.assert_array_equal(delivered[:5], 0.0)
    alpha = 1.0 - math.exp(-dt / tau)
    np.testing.assert_allclose(delivered[5], [0.2 * alpha, -0.2 * alpha], rtol=1e-12)
    np.testing.assert_allclose(delivered[6], [0.2 * (1 - (1 - alpha) ** 2), -0.2 * (1 - (1 - alpha) ** 2)])


def test_commands_inside_the_esc_dead_band_give_no_thrust_and_just_outside_pass():
    # the T200's smallest thrust, 0.02 kgf, over its 5.25 kgf forward maximum at 16 V
    band = 0.02 / 5.25
    assert T200_16V.dead_band == pytest.approx(band)
    instant = ThrusterModel(forward_max=1.0, reverse_max=1.0, dead_band=band)
    inside, outside = 0.99 * band, 1.01 * band
    np.testing.assert_array_equal(
        respond(np.array([inside, -inside, outside, -outside]), np.zeros(4), 0.01, instant),
        [0.0, 0.0, outside, -outside],
    )
    with pytest.raises(ValueError, match="dead_band"):
        ThrusterModel(forward_max=1.0, reverse_max=1.0, dead_band=1.0)


def test_the_motor_state_is_one_value_per_thruster():
    with pytest.raises(ValueError, match="motors must have the command's shape"):
        deliver(np.zeros(8), np.zeros(1), np.ones(8), 0.01, T200_16V)


def test_invalid_models_and_steps_are_refused():
    with pytest.raises(ValueError, match="positive"):
        ThrusterModel(forward_max=0.0, reverse_max=1.0)
    with pytest.raises(ValueError, match="time_constant"):
        ThrusterModel(forward_max=1.0, reverse_max=1.0, time_constant=-0.1)
    with pytest.raises(ValueError, match="dt"):
        respond(np.zeros(1), np.zeros(1), 0.0, LAG_ONLY)


def test_a_command_at_the_reach_is_delivered_unclipped_and_one_beyond_is_clipped():
    """command_reach: with lag tau and rate r, T_prev + reach moves the motor by exactly r dt."""
    model = ThrusterModel(forward_max=1.0, reverse_max=1.0, time_constant=0.076, rate_limit=10.0)
    dt, previous = 0.01, np.array([0.2])
    reach = command_reach(dt, model)
    assert reach == pytest.approx(10.0 * dt / (1.0 - math.exp(-dt / 0.076)), rel=1e-12)
    inside = respond(previous + 0.999 * reach, previous, dt, model)
    beyond = respond(previous + 2.0 * reach, previous, dt, model)
    assert inside[0] - previous[0] == pytest.approx(0.999 * 10.0 * dt, rel=1e-9)  # the lag alone
    assert beyond[0] - previous[0] == pytest.approx(10.0 * dt, rel=1e-12)  # clipped at the rate


def test_in_the_closed_loop_each_rows_delivered_thrust_already_answers_that_rows_command():
    """The Heavy's frame: delivered_k = delivered_{k-1} + alpha (command_k - delivered_{k-1}) on every row
    where neither the dead band nor the rate limit acts (thruster 2 stays healthy in the helix), so the
    loop applies the command of step k within step k, with no extra step of delay."""
    from closedloop import simulate

    run = simulate("helix", allocator="linf", duration=2.0)
    alpha = 1.0 - math.exp(-0.01 / T200_16V.time_constant)
    command, delivered = run["thrust_2"].to_numpy(), run["delivered_2"].to_numpy()
    previous = np.concatenate([[0.0], delivered[:-1]])
    free = (np.abs(command) > T200_16V.dead_band) & (
        np.abs(alpha * (command - previous)) < 0.999 * T200_16V.rate_limit * 0.01
    )
    assert free.sum() > 150
    np.testing.assert_allclose(delivered[free], (previous + alpha * (command - previous))[free], atol=1e-12)
    one_step_late = np.concatenate([[0.0, 0.0], delivered[:-2]])
    late = one_step_late + alpha * (np.concatenate([[0.0], command[:-1]]) - one_step_late)
    assert not np.allclose(delivered[free], late[free], atol=1e-6)


def test_a_negative_step_ramps_down_at_the_rate_limit_too():
    fast = ThrusterModel(forward_max=50.0, reverse_max=50.0, rate_limit=10.0)  # 0.1 per 10 ms step
    thrust = np.zeros(1)
    seen = []
    for _ in range(12):
        thrust = respond(np.array([-1.0]), thrust, 0.01, fast)
        seen.append(float(thrust[0]))
    np.testing.assert_allclose(seen, [-0.1 * k for k in range(1, 11)] + [-1.0, -1.0], atol=1e-12)


def test_a_rate_limit_below_one_per_second_is_a_slow_thruster_not_an_error():
    slow = ThrusterModel(forward_max=1.0, reverse_max=1.0, rate_limit=0.5)  # 0.005 per 10 ms step
    np.testing.assert_allclose(respond(np.array([1.0]), np.zeros(1), 0.01, slow), [0.005], rtol=1e-12)


def test_per_thruster_upper_bounds_clip_each_thruster_to_its_own():
    model = ThrusterModel(forward_max=1.0, reverse_max=1.0)
    clipped = respond(np.array([0.9, 0.9, -0.9]), np.zeros(3), 0.01, model, upper=np.array([0.5, 1.0, 1.0]))
    np.testing.assert_allclose(clipped, [0.5, 0.9, -0.9])


def test_deliver_honours_per_thruster_bounds_in_the_motor_state_and_the_water():
    model = ThrusterModel(forward_max=1.0, reverse_max=1.0)
    lower, upper = np.array([-0.2, -1.0]), np.array([1.0, 0.3])
    motors, delivered = deliver(
        np.array([-0.9, 0.9]), np.zeros(2), np.array([0.5, 1.0]), 0.01, model, lower, upper
    )
    np.testing.assert_allclose(motors, [-0.2, 0.3])
    np.testing.assert_allclose(delivered, [-0.1, 0.3])


def test_a_command_of_exactly_the_t200s_smallest_thrust_is_delivered():
    # the dead band is the T200's smallest thrust (0.02 kgf): a command of exactly that much is delivered
    band = T200_16V.dead_band
    instant = ThrusterModel(forward_max=1.0, reverse_max=1.0, dead_band=band)
    np.testing.assert_array_equal(respond(np.array([band, -band]), np.zeros(2), 0.01, instant), [band, -band])


def test_without_lag_the_reach_is_the_rate_limits_step():
    # alpha = 1 without lag: the motor may move by rate * dt, so commands up to that far are unclipped
    model = ThrusterModel(forward_max=1.0, reverse_max=1.0, rate_limit=10.0)
    assert command_reach(0.01, model) == pytest.approx(0.1, rel=1e-12)
    assert command_reach(0.01, LAG_ONLY) == math.inf


def test_the_motors_thrust_is_a_float_array_for_integer_commands_and_bounds():
    model = ThrusterModel(forward_max=1.0, reverse_max=1.0)
    thrust = respond(np.array([2, -2, 0]), np.zeros(3, dtype=int), 0.01, model, np.array([-1]), np.array([1]))
    assert thrust.dtype == np.float64
    np.testing.assert_array_equal(thrust, [1.0, -1.0, 0.0])


def test_zero_reverse_thrust_and_zero_rate_limit_are_refused_with_the_field_named():
    with pytest.raises(ValueError, match="thrust limits must be positive"):
        ThrusterModel(forward_max=1.0, reverse_max=0.0)
    with pytest.raises(ValueError, match="rate_limit"):
        ThrusterModel(forward_max=1.0, reverse_max=1.0, rate_limit=0.0)


def test_a_motor_state_of_the_wrong_shape_is_named_with_both_shapes():
    with pytest.raises(ValueError, match=r"shape \(8,\), got \(1,\)"):
        deliver(np.zeros(8), np.zeros(1), np.ones(8), 0.01, T200_16V)
