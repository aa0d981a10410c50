"""Null-space excitation (allocators.excitation): the wrench never changes, bounds always hold, and it
switches off at saturation; the signal really spans the null space."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import allocators
from allocators.excitation import Excitation, Excited, MultiSine, Prbs, weighted_null_space
from plant import vehicles
from tests.oracles import utilisation_lp

LAYOUTS = {name: vehicles.get(name) for name in ("odin", "bluerov2-heavy")}
METHODS = ("linf", "qp", "wpinv", "pinv")


@st.composite
def cases(draw: st.DrawFn) -> tuple[str, str, np.ndarray, np.ndarray, float, Excitation, bool]:
    layout = draw(st.sampled_from(sorted(LAYOUTS)))
    method = draw(st.sampled_from(METHODS))
    vehicle = LAYOUTS[layout]
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    direction = rng.normal(size=vehicle.dofs)
    weights = rng.choice([1.0, 1.0, 0.5, 0.0], size=vehicle.thruster_count) * rng.uniform(0.3, 1.0)
    weights[0] = 1.0
    # demands from zero to beyond the attainable set, many at the edge (utilisation 0.85 .. 1.05)
    edge = utilisation_lp(vehicle.effectiveness * weights, direction, *vehicle.bounds)
    share = draw(st.sampled_from([0.0, 0.1, 0.5, 0.85, 0.9, 0.95, 0.999, 1.0, 1.05]))
    demand = direction * share / edge if math.isfinite(edge) and edge > 0 else direction * 0.0
    spectrum = draw(st.sampled_from([MultiSine(), MultiSine((0.2,)), Prbs(0.3, 5)]))
    excitation = Excitation(
        amplitude=draw(st.sampled_from([0.05, 0.3, 1.0])),
        spectrum=spectrum,
        budget=draw(st.sampled_from([0.5, 1.0])),
    )
    time = draw(st.floats(0.0, 100.0))
    return layout, method, demand, weights, time, excitation, draw(st.booleans())


@given(case=cases())
def test_excitation_never_changes_the_wrench_nor_breaks_the_bounds(case):
    layout, method, demand, weights, time, excitation, boxed = case
    vehicle = LAYOUTS[layout]
    allocator = allocators.create(method, vehicle.effectiveness, bounds=vehicle.bounds)
    lower, upper = vehicle.bounds
    box = {}
    if boxed:  # a rate-limit box around a previous thrust, as closedloop's rate_box passes
        previous = np.clip(np.linspace(-0.5, 0.5, vehicle.thruster_count), lower, upper)
        box = {"lower": np.maximum(previous - 0.2, lower), "upper": np.minimum(previous + 0.2, upper)}
    plain = allocator.allocate(demand, weights, **box)
    excited = Excited(allocator, excitation).allocate(demand, weights, time=time, **box)
    assert np.max(np.abs(excited.achieved - plain.achieved)) <= 1e-9
    low, high = plain.bounds
    assert np.all(excited.thrust >= low) and np.all(excited.thrust <= high)
    assert 0.0 <= excited.excitation <= 1.0
    assert np.max(np.abs(excited.thrust - plain.thrust)) <= excitation.amplitude * excited.excitation + 1e-12
    assert excited.outcome == plain.outcome and excited.rescue == plain.rescue


@pytest.mark.parametrize("layout", sorted(LAYOUTS))
def test_excitation_is_off_at_saturation_and_fades_below_it(layout):
    vehicle = LAYOUTS[layout]
    allocator = allocators.create("linf", vehicle.effectiveness, bounds=vehicle.bounds)
    excited = Excited(allocator, Excitation(amplitude=0.2, off_above=0.9, fade=0.1))
    direction = np.linspace(1.0, -0.5, vehicle.dofs)
    edge = utilisation_lp(vehicle.effectiveness, direction, *vehicle.bounds)
    time = 1.3  # a time where the multi-sine is far from zero
    saturated = excited.allocate(direction / edge, time=time)
    assert saturated.excitation == 0.0
    np.testing.assert_array_equal(saturated.thrust, allocator.allocate(direction / edge).thrust)
    fading = excited.allocate(0.85 * direction / edge, time=time)  # utilisation 0.85: half-way down the fade
    assert 0.0 < fading.excitation <= 0.5 + 1e-9
    light = excited.allocate(0.2 * direction / edge, time=time)
    assert light.excitation == pytest.approx(1.0)


def test_excitation_is_off_outside_its_window():
    allocator = allocators.create("linf")
    excited = Excited(allocator, Excitation(start=5.0, duration=10.0))
    demand = np.array([0.2, 0.1, 0.05])
    assert excited.allocate(demand, time=4.99).excitation == 0.0
    assert excited.allocate(demand, time=15.0).excitation == 0.0
    assert excited.allocate(demand, time=6.3).excitation > 0.0


@pytest.mark.parametrize("spectrum", [MultiSine(), Prbs(0.2, 6)])
@pytest.mark.parametrize("layout", sorted(LAYOUTS))
def test_excitation_spans_the_whole_null_space_over_a_run(layout, spectrum):
    """Persistent excitation: the added thrusts over 20 s have rank m - rank B, the null space's dimension."""
    vehicle = LAYOUTS[layout]
    allocator = allocators.create("linf", vehicle.effectiveness, bounds=vehicle.bounds)
    excited = Excited(allocator, Excitation(amplitude=0.1, spectrum=spectrum))
    demand = 0.1 * np.ones(vehicle.dofs)
    plain = allocator.allocate(demand).thrust
    added = np.array([excited.allocate(demand, time=t).thrust - plain for t in np.arange(0.0, 20.0, 0.05)])
    nullity = vehicle.thruster_count - np.linalg.matrix_rank(vehicle.effectiveness)
    assert np.linalg.matrix_rank(added, tol=1e-6) == nullity
    np.testing.assert_allclose(added @ vehicle.effectiveness.T, 0.0, atol=1e-12)


def test_a_dead_thruster_is_excited_alone_on_odin():
    """Odin with thruster 1 believed dead: the only null direction of B W is that thruster itself."""
    basis = weighted_null_space(allocators.ODIN_EFFECTIVENESS, np.array([0.0, 1.0, 1.0, 1.0]))
    np.testing.assert_allclose(np.abs(basis[:, 0]), [1.0, 0.0, 0.0, 0.0], atol=1e-12)


def test_spectra_stay_within_unit_amplitude():
    times = np.arange(0.0, 30.0, 0.01)
    sines = np.array([MultiSine((0.1, 0.37, 0.9)).signal(t, 2) for t in times])
    assert np.max(np.abs(sines)) <= 1.0 and np.max(np.abs(sines)) > 0.5
    bits = np.array([Prbs(0.1, 5).signal(t, 3) for t in times])
    assert set(np.unique(bits)) == {-1.0, 1.0}


@pytest.mark.parametrize(
    ("options", "word"),
    [
        ({"amplitude": 0.0}, "amplitude"),
        ({"amplitude": 1.5}, "amplitude"),
        ({"budget": 0.0}, "budget"),
        ({"off_above": 1.2}, "off_above"),
        ({"fade": 0.95}, "fade"),
        ({"duration": 0.0}, "duration"),
        ({"spectrum": "sine"}, "spectrum"),
    ],
)
def test_a_bad_excitation_is_refused_naming_the_field(options, word):
    with pytest.raises(ValueError, match=word):
        Excitation(**options)


def test_bad_spectra_are_refused():
    with pytest.raises(ValueError, match="frequencies"):
        MultiSine((0.0,))
    with pytest.raises(ValueError, match="period"):
        Prbs(-1.0)


def test_simulate_with_excitation_meets_the_same_demand_and_reports_the_level():
    from closedloop.simulate import simulate

    frame = simulate("circle", fault_knowledge="true", excitation=Excitation(amplitude=0.2), duration=3.0)
    demand = frame[["demand_X", "demand_Y", "demand_N"]].to_numpy()
    achieved = frame[["achieved_X", "achieved_Y", "achieved_N"]].to_numpy()
    met = frame.feasible.to_numpy()
    assert met.sum() > 100  # the start is saturated (the circle starts 1.1 m off), the rest is not
    np.testing.assert_allclose(achieved[met], demand[met], atol=1e-6)
    assert frame.excitation[met].max() > 0.5 and frame.attrs["excitation"] == Excitation(amplitude=0.2)
    plain = simulate("circle", fault_knowledge="true", duration=3.0)
    assert "excitation" not in plain and "excitation" not in plain.attrs
    thrust = frame[[f"thrust_{i}" for i in range(1, 5)]].to_numpy()
    assert np.abs(thrust - plain[[f"thrust_{i}" for i in range(1, 5)]].to_numpy()).max() > 0.05
