"""One scenario type and one registry for every vehicle; the Heavy's flat-out surge figure recomputed."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import linprog

from closedloop import Scenario, scenarios
from closedloop.trajectories import Circle, Hold
from plant.t200 import T200_16V
from plant.vehicles import bluerov2_heavy

ODIN = [
    "circle",
    "circle-healthy",
    "sinusoid",
    "sinusoid-healthy",
    "straight",
    "straight-healthy",
    "comparison",
]
EVERY = [
    *ODIN,
    "helix",
    "helix-healthy",
    "lawnmower",
    "lawnmower-healthy",
    "station-keeping",
    "station-keeping-healthy",
    "helix-fast",
    "helix-fast-healthy",
]


def test_one_registry_lists_every_scenario_and_each_names_its_vehicle():
    assert scenarios.names() == EVERY
    assert scenarios.names("odin") == ODIN
    assert scenarios.names("bluerov2-heavy") == EVERY[len(ODIN) :]
    for name in EVERY:
        case = scenarios.get(name)
        assert case.vehicle == ("odin" if name in ODIN else "bluerov2-heavy")
        assert case.dofs == (3 if case.vehicle == "odin" else 6)
        assert len(case.initial_state) == 2 * case.dofs


def test_an_unknown_name_lists_every_scenario():
    with pytest.raises(KeyError) as raised:
        scenarios.get("spiral")
    assert str(raised.value) == f"unknown scenario 'spiral'; valid names: {', '.join(EVERY)}"


def test_a_scenario_refuses_a_nan_or_mismatched_initial_state_and_a_bad_duration():
    with pytest.raises(ValueError, match="initial state must be finite"):
        Scenario("bad", Circle(), initial=(0.0, math.nan, 0.0), duration=1.0)
    with pytest.raises(ValueError, match="initial state must be finite"):
        Scenario("bad", Hold(), initial=(0.0,) * 6, duration=1.0, initial_velocity=(math.inf,) + (0.0,) * 5)
    with pytest.raises(ValueError, match="as many entries"):
        Scenario("bad", Circle(), initial=(0.0, 0.0, 0.0), duration=1.0, initial_velocity=(0.0,) * 6)
    with pytest.raises(ValueError, match=r"3 .* or 6 entries"):
        Scenario("bad", Circle(), initial=(0.0, 0.0), duration=1.0)
    with pytest.raises(ValueError, match="duration must be positive"):
        Scenario("bad", Circle(), initial=(0.0, 0.0, 0.0), duration=math.nan)


def test_the_healthy_twin_is_the_same_manoeuvre_without_fault():
    faulted, healthy = scenarios.get("helix"), scenarios.get("helix-healthy")
    assert healthy.trajectory == faulted.trajectory and healthy.initial == faulted.initial
    np.testing.assert_array_equal(healthy.faults.at(np.array([5.0, 15.0, 55.0])), np.ones((3, 8)))


def test_the_heavys_largest_pure_surge_force_and_speed_are_the_docstrings():
    # an independent LP (scipy HiGHS) over the T200 bounds at 16 V: max X with the other five rows zero
    vehicle = bluerov2_heavy(thruster_model=T200_16V)
    b = vehicle.thrust_matrix
    bounds = [(-T200_16V.reverse_max, T200_16V.forward_max)] * 8
    best = linprog(-b[0], A_eq=b[1:], b_eq=np.zeros(5), bounds=bounds, method="highs")
    assert best.status == 0
    surge = -best.fun
    assert surge == pytest.approx(129.7, abs=0.05)
    naive = T200_16V.forward_max * np.abs(b[0]).sum()  # every horizontal thruster forward: 146 N
    assert naive == pytest.approx(145.6, abs=0.05) and surge < naive
    # steady speed: X_u u + X_u|u| u^2 = X, by the quadratic formula on the published coefficients
    linear, quadratic = 13.7, 141.0
    speed = (-linear + math.sqrt(linear**2 + 4.0 * quadratic * surge)) / (2.0 * quadratic)
    assert speed == pytest.approx(0.91, abs=0.005)
    assert "129.7 N" in scenarios.__doc__ and "0.91 m/s" in scenarios.__doc__


@pytest.mark.parametrize("name", ["circle", "sinusoid"])
def test_odins_healthy_twins_are_the_faulted_scenarios_without_faults(name):
    faulted, twin = scenarios.get(name), scenarios.get(f"{name}-healthy")
    assert (twin.trajectory, twin.initial, twin.duration, twin.vehicle) == (
        faulted.trajectory,
        faulted.initial,
        faulted.duration,
        faulted.vehicle,
    )
    times = np.linspace(0.0, faulted.duration, 301)
    assert np.all(twin.faults.at(times) == 1.0) and np.any(faulted.faults.at(times) < 1.0)
