"""The estimators' compiled model is the vehicle's own model: same rhs, RK4 step and Jacobian to rounding."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from closedloop.compiled import CompiledModel
from plant import vehicles
from plant.environment import Water
from plant.integrators import rk4_step
from plant.rigid_body import PitchSingularityError


def _states(vehicle: vehicles.Vehicle, count: int = 50) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(3)
    states = rng.uniform(-0.8, 0.8, (count, 2 * vehicle.dofs))
    forces = rng.uniform(-40.0, 40.0, (count, vehicle.dofs))
    return states, forces


@pytest.mark.parametrize("name", ["odin", "bluerov2-heavy"])
def test_compiled_rhs_step_and_jacobian_equal_the_vehicles_numpy_model(name: str) -> None:
    vehicle = vehicles.get(name)
    model = CompiledModel(vehicle, 0.01)
    assert model.compiled
    for state, tau in zip(*_states(vehicle), strict=True):
        derivative = vehicle.rhs(state, tau)
        np.testing.assert_allclose(model.rhs(state, tau), derivative, rtol=1e-12, atol=1e-12)
        following = rk4_step(lambda x, tau=tau: vehicle.rhs(x, tau), state, 0.01)
        np.testing.assert_allclose(model.step(state, tau), following, rtol=1e-13, atol=1e-14)
        np.testing.assert_allclose(model.jacobian(state, tau), vehicle.jacobian(state, tau), atol=1e-10)


@pytest.mark.parametrize("name", ["odin", "bluerov2-heavy"])
def test_the_plants_step_in_water_equals_the_vehicles_numpy_step_in_water(name: str) -> None:
    # what ConditionedPlant steps through: current from the state, external force and quadratic drag
    # from the water it was built with (Odin: the numpy fallback, the same numbers exactly)
    vehicle = vehicles.get(name)
    still = Water(external_force=(3.0, -2.0, 0.5), quadratic=0.7)
    model = CompiledModel(vehicle, 0.01, current=True, water=still)
    assert model.compiled == (vehicle.dofs == 6)
    rng = np.random.default_rng(5)
    for state, tau in zip(*_states(vehicle, 20), strict=True):
        current = rng.uniform(-0.4, 0.4, 2)
        water = Water(
            current=(float(current[0]), float(current[1])), external_force=(3.0, -2.0, 0.5), quadratic=0.7
        )
        expected = vehicle.step_in_water(state, tau, water, 0.01)
        np.testing.assert_allclose(
            model.step(np.concatenate([state, current]), tau), expected, rtol=1e-12, atol=1e-13
        )


def test_compiled_outputs_are_fresh_arrays_not_views_of_the_buffer() -> None:
    vehicle = vehicles.get("bluerov2-heavy")
    model = CompiledModel(vehicle, 0.01)
    states, forces = _states(vehicle, 2)
    first = model.step(states[0], forces[0])
    kept = first.copy()
    model.step(states[1], forces[1])
    np.testing.assert_array_equal(first, kept)


def test_compiled_model_refuses_the_pitch_singularity_like_the_numpy_model() -> None:
    vehicle = vehicles.get("bluerov2-heavy")
    state = np.zeros(12)
    state[4] = np.pi / 2
    with pytest.raises(PitchSingularityError):
        vehicle.rhs(state, np.zeros(6))
    with pytest.raises(PitchSingularityError):
        CompiledModel(vehicle, 0.01).step(state, np.zeros(6))


def test_without_casadi_the_model_is_the_vehicles_numpy_rhs_rk4_and_jacobian(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    import closedloop.compiled

    def missing() -> None:
        raise ImportError("no casadi")

    monkeypatch.setattr(closedloop.compiled, "casadi", missing)
    vehicle = vehicles.get("bluerov2-heavy")
    model = CompiledModel(vehicle, 0.01)
    assert not model.compiled
    states, forces = _states(vehicle, 3)
    for state, tau in zip(states, forces, strict=True):
        np.testing.assert_array_equal(model.rhs(state, tau), vehicle.rhs(state, tau))
        following = rk4_step(lambda x, tau=tau: vehicle.rhs(x, tau), state, 0.01)
        np.testing.assert_array_equal(model.step(state, tau), following)
        np.testing.assert_array_equal(model.jacobian(state, tau), vehicle.jacobian(state, tau))


@pytest.mark.parametrize("current", [False, True])
def test_machine_code_gives_the_virtual_machines_numbers(
    current: bool, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # the same operations in the same order, one rounding each (-ffp-contract=off): equal, not close
    monkeypatch.setenv("AUV_ALLOC_CACHE", str(tmp_path))
    vehicle = vehicles.get("bluerov2-heavy")
    native = CompiledModel(vehicle, 0.01, current=current)
    interpreted = CompiledModel(vehicle, 0.01, current=current, native=False)
    states, forces = _states(vehicle, 30)
    if current:
        states = np.column_stack([states, np.random.default_rng(8).uniform(-0.4, 0.4, (30, 2))])
    for state, tau in zip(states, forces, strict=True):
        for name in ("rhs", "step", "jacobian"):
            np.testing.assert_array_equal(
                getattr(native, name)(state, tau), getattr(interpreted, name)(state, tau), err_msg=name
            )
    assert native.native and not interpreted.native
    assert len(list(tmp_path.glob("*.so"))) == 3  # rhs, rk4 and jacobian, one library each


def test_a_model_is_compiled_once_then_loaded_from_the_cache(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import closedloop.compiled

    monkeypatch.setenv("AUV_ALLOC_CACHE", str(tmp_path))
    compiles = []
    original = closedloop.compiled._compile
    monkeypatch.setattr(
        closedloop.compiled, "_compile", lambda *arguments: compiles.append(1) or original(*arguments)
    )
    vehicle = vehicles.get("odin")
    state, tau = np.array([0.1, -0.2, 0.3, 0.1, 0.0, -0.1]), np.array([10.0, -5.0, 2.0])
    first = CompiledModel(vehicle, 0.01).step(state, tau)
    assert len(compiles) == 3
    monkeypatch.setattr(closedloop.compiled, "_LOADED", {})  # as a new process would start
    np.testing.assert_array_equal(CompiledModel(vehicle, 0.01).step(state, tau), first)
    assert len(compiles) == 3, "the second model compiled again instead of loading the cached library"
    assert not list(tmp_path.glob("**/*.c")), "the temporary C files are left behind"


def test_without_a_c_compiler_the_virtual_machine_runs_with_the_same_numbers(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("AUV_ALLOC_CACHE", str(tmp_path))
    monkeypatch.setenv("CC", "no-such-compiler-here")
    vehicle = vehicles.get("bluerov2-heavy")
    model = CompiledModel(vehicle, 0.01)
    states, forces = _states(vehicle, 3)
    for state, tau in zip(states, forces, strict=True):
        np.testing.assert_array_equal(
            model.step(state, tau), CompiledModel(vehicle, 0.01, native=False).step(state, tau)
        )
    assert not model.native
    assert not list(tmp_path.iterdir())


def test_a_failing_compiler_leaves_the_virtual_machine_and_no_library(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    compiler = tmp_path / "broken-cc"
    compiler.write_text("#!/bin/sh\nexit 1\n")
    compiler.chmod(0o755)
    monkeypatch.setenv("AUV_ALLOC_CACHE", str(tmp_path / "cache"))
    monkeypatch.setenv("CC", str(compiler))
    model = CompiledModel(vehicles.get("bluerov2-heavy"), 0.01)
    model.rhs(np.zeros(12), np.zeros(6))
    assert not model.native
    assert not list((tmp_path / "cache").glob("*.so"))
