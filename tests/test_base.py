"""The allocator core: plans, frozen options, threads, bounds, the one dead-thruster rule, register()."""

from __future__ import annotations

import threading

import numpy as np
import pytest

import allocators
from allocators import BoundsError, OptionError, Outcome
from plant.layouts import LAYOUTS
from tests.oracles import box_utilisation_bisection, least_l1_residual, utilisation_lp

ODIN = allocators.ODIN_EFFECTIVENESS
NEARLY_DEAD = np.array([1e-12, 1e-12, 1.0, 1.0])
#: Every registered allocator with options that make it applicable to a 6 x 8 layout.
SIX_BY_EIGHT = [name for name in allocators.names() if name != "qpso-1d"]


def _demands(rows: int, dofs: int, seed: int) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-0.6, 0.6, size=(rows, dofs))


@pytest.mark.parametrize("name", allocators.names())
def test_one_allocator_shared_by_8_threads_answers_bit_identically_to_serial_use(name):
    allocator = allocators.create(name)
    demands = _demands(24, 3, seed=1)
    weights = np.array([[1.0, 0.75, 0.5, 1.0], [0.0, 1.0, 1.0, 1.0], [1.0, 1.0, 1.0, 1.0]])
    serial = {
        (i, j): allocator.allocate(d, w).thrust for i, d in enumerate(demands) for j, w in enumerate(weights)
    }
    threaded: dict[tuple[int, int], np.ndarray] = {}
    errors: list[BaseException] = []

    def work(offset: int) -> None:
        try:
            for i in range(offset, len(demands), 8):
                for j, w in enumerate(weights):
                    threaded[i, j] = allocator.allocate(demands[i], w).thrust
        except BaseException as exc:  # re-raised below, in the test's thread
            errors.append(exc)

    threads = [threading.Thread(target=work, args=(offset,)) for offset in range(8)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert not errors, errors
    assert threaded.keys() == serial.keys()
    for key, thrust in serial.items():
        np.testing.assert_array_equal(threaded[key], thrust, err_msg=f"{name} {key}")


@pytest.mark.parametrize("name", ["linf", "qp-osqp", "linf-cvxpy", "hybrid", "direct", "wpinv"])
def test_8_threads_building_the_same_and_different_plans_at_once_answer_as_a_fresh_serial_allocator(name):
    """An allocator with an empty plan cache; 8 threads released together by a barrier ask for weights
    nobody has asked for yet (each thread its own vector, and one vector all share), so plans are built
    concurrently; every answer equals a second, serially used allocator's."""
    shared = np.array([1.0, 0.6, 1.0, 0.8])
    own = [np.array([1.0, 1.0, 1.0, 1.0]) - 0.05 * np.eye(4)[i % 4] * (1 + i) for i in range(8)]
    demands = _demands(8, 3, seed=5)
    reference = allocators.create(name)
    expected = {
        (i, kind): reference.allocate(demands[i], w).thrust
        for i in range(8)
        for kind, w in (("shared", shared), ("own", own[i]))
    }
    allocator = allocators.create(name)
    barrier = threading.Barrier(8)
    answers: dict[tuple[int, str], np.ndarray] = {}
    errors: list[BaseException] = []

    def work(i: int) -> None:
        try:
            barrier.wait()
            answers[i, "shared"] = allocator.allocate(demands[i], shared).thrust
            answers[i, "own"] = allocator.allocate(demands[i], own[i]).thrust
        except BaseException as exc:  # re-raised below, in the test's thread
            errors.append(exc)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(8)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert not errors, errors
    assert answers.keys() == expected.keys()
    for key, thrust in expected.items():
        np.testing.assert_allclose(answers[key], thrust, rtol=0, atol=1e-12, err_msg=f"{name} {key}")


def test_a_plan_shared_by_8_threads_gives_the_serial_thrusts():
    plan = allocators.create("qp-osqp", LAYOUTS["vectored-eight"]()).prepare()
    demands = _demands(64, 6, seed=2)
    serial = np.array([plan.thrust(d) for d in demands])
    out = np.zeros_like(serial)

    def work(offset: int) -> None:
        for i in range(offset, len(demands), 8):
            plan.thrust(demands[i], out=out[i])

    threads = [threading.Thread(target=work, args=(offset,)) for offset in range(8)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    np.testing.assert_array_equal(out, serial)


@pytest.mark.parametrize("name", allocators.names())
def test_options_are_fixed_at_creation(name):
    allocator = allocators.create(name)
    with pytest.raises(OptionError, match="fixed when it is created"):
        allocator.tolerance = 0.5
    plan = allocator.prepare()
    with pytest.raises(OptionError):
        plan.weights = np.zeros(4)
    assert not plan.weights.flags.writeable and not plan.effective.flags.writeable


def test_setting_base_after_the_first_call_raises_instead_of_answering_stale():
    allocator = allocators.create("wpinv")
    allocator.allocate([0.1, 0.2, 0.3])
    with pytest.raises(OptionError):
        allocator.base = "pinv"


@pytest.mark.parametrize("name", allocators.names())
def test_method_is_the_name_created_under(name):
    assert allocators.create(name).method == name
    assert allocators.create(name).allocate([0.1, 0.0, 0.0]).method == name


def test_a_directly_built_pseudo_inverse_reports_the_registry_name_of_its_options():
    from allocators.pseudo_inverse import PseudoInverse

    assert PseudoInverse(base="pinv").method == "pinv"
    assert PseudoInverse(base="wpinv", saturation="scale").method == "scale"
    assert PseudoInverse(base="pinv", saturation="scale").method == "scale(base=pinv)"


def test_weights_that_drift_by_float_noise_share_one_plan():
    allocator = allocators.create("linf")
    weights = np.array([1.0, 0.75, 0.5, 1.0])
    first = allocator._plans(weights)
    assert allocator._plans(weights - 1e-12) is first
    assert allocator._plans(weights - 1e-6) is not first


@pytest.mark.parametrize("name", allocators.names())
def test_nearly_dead_weights_are_answered_by_every_allocator_with_one_verdict(name):
    """w = [1e-12, 1e-12, 1, 1] leaves Odin two live thrusters: rank 2, the same for every method."""
    result = allocators.create(name).allocate([0.1, 0.05, 0.02], NEARLY_DEAD)
    assert np.all(np.isfinite(result.thrust)) and np.all(np.abs(result.thrust) <= 1.0)
    if name != "pinv":  # pinv ignores the weights by design
        assert result.rank_deficient


@pytest.mark.parametrize("name", allocators.names())
def test_static_asymmetric_bounds_are_respected(name):
    lower, upper = -0.8 * np.ones(4), np.ones(4)
    allocator = allocators.create(name, bounds=(lower, upper))
    batch = allocator.allocate_many(_demands(40, 3, seed=3) * 2.0, [1.0, 0.75, 0.5, 1.0])
    assert np.all(batch.thrust >= lower) and np.all(batch.thrust <= upper)
    np.testing.assert_allclose(batch.achieved, (batch.thrust * batch.weights) @ ODIN.T, atol=1e-12)


@pytest.mark.parametrize("name", ["linf", "linf-cvxpy", "casadi", "direct"])
def test_exact_allocators_meet_the_minimum_utilisation_under_asymmetric_bounds(name):
    """The l-inf family minimises max_i max(T_i / u_i, T_i / l_i); the oracle is an independent LP."""
    lower, upper = np.array([-0.8, -0.6, -0.9, -0.7]), np.array([1.0, 0.9, 1.0, 0.8])
    weights = np.array([1.0, 0.75, 0.5, 1.0])
    allocator = allocators.create(name, bounds=(lower, upper))
    checked = 0
    for demand in _demands(60, 3, seed=4) * 0.6:
        optimum = utilisation_lp(ODIN * weights, demand, lower, upper)
        if optimum > 1.0:
            continue
        checked += 1
        result = allocator.allocate(demand, weights)
        assert result.feasible, result.status
        used = np.max(np.maximum(result.thrust / upper, result.thrust / lower))
        if name == "direct":  # Durham maximises lambda; with asymmetric bounds that is not min utilisation
            assert used <= 1.0 + 1e-9
        else:
            assert used == pytest.approx(optimum, abs=1e-7)
    assert checked >= 20


def _rate_boxes(thrusters: int, rows: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Boxes T_prev +- 0.1 around random previous thrusts, most of which exclude zero."""
    rng = np.random.default_rng(seed)
    previous = rng.uniform(-0.9, 0.9, size=(rows, thrusters))
    return np.clip(previous - 0.1, -1, 1), np.clip(previous + 0.1, -1, 1)


@pytest.mark.parametrize("name", ["linf", "linf-cvxpy", "qp", "qp-osqp", "casadi-qp"])
@pytest.mark.parametrize("layout", ["odin", "vectored-eight"])
def test_per_call_rate_boxes_that_exclude_zero_are_honoured_exactly(name, layout):
    effectiveness = LAYOUTS[layout]()
    m = effectiveness.shape[1]
    options = {"problem": "qp"} if name == "casadi-qp" else {}
    allocator = allocators.create(name.removesuffix("-qp"), effectiveness, **options)
    lows, highs = _rate_boxes(m, 30, seed=5)
    excludes_zero = 0
    for low, high in zip(lows, highs, strict=True):
        excludes_zero += bool(np.any((low > 0) | (high < 0)))
        inside = (low + high) / 2 + np.random.default_rng(6).uniform(-0.05, 0.05, m)
        for demand in (effectiveness @ inside, effectiveness @ inside + 0.5):
            result = allocator.allocate(demand, lower=low, upper=high)
            assert np.all(result.thrust >= low) and np.all(result.thrust <= high), name
            residual = least_l1_residual(effectiveness, demand, low, high)
            if residual <= 1e-9:
                assert result.feasible and result.outcome is Outcome.OPTIMAL, result.status
                if name.startswith("linf"):
                    assert np.max(np.maximum(result.thrust, -result.thrust)) == pytest.approx(
                        box_utilisation_bisection(
                            effectiveness, demand, -np.ones(m), np.ones(m), low, high, steps=40
                        ),
                        abs=1e-6,
                    )
            else:
                assert not result.feasible and result.outcome is Outcome.LEAST_RESIDUAL
    assert excludes_zero >= 20


@pytest.mark.parametrize("name", ["wpinv", "qpso", "hybrid", "direct", "scale"])
def test_methods_without_per_call_bounds_route_to_the_exact_lp_and_say_so(name):
    low, high = np.array([0.1, 0.1, -0.5, -0.8]), np.array([0.3, 0.6, 0.2, -0.5])
    result = allocators.create(name).allocate([0.1, 0.1, 0.05], lower=low, upper=high)
    assert np.all(result.thrust >= low) and np.all(result.thrust <= high)
    if name != "wpinv":  # truncation clips to the box itself
        assert result.fallback is not None


def test_bad_bounds_name_the_problem():
    with pytest.raises(BoundsError, match="lower bound must be < 0"):
        allocators.create("linf", bounds=(np.zeros(4), np.ones(4)))
    with pytest.raises(BoundsError, match="non-finite"):
        allocators.create("linf", bounds=(-np.inf, 1.0))
    with pytest.raises(BoundsError, match="shape"):
        allocators.create("linf", bounds=(-np.ones(3), np.ones(3)))
    with pytest.raises(BoundsError, match="no thrust for thruster"):
        allocators.create("linf").allocate([0.1, 0.1, 0.1], lower=[0.5] * 4, upper=[0.2] * 4)


@pytest.mark.parametrize("name", allocators.names())
def test_no_allocator_returns_a_non_finite_thrust_for_a_demand_of_1e308(name):
    result = allocators.create(name).allocate([1e308, 1e308, -1e308])
    assert np.all(np.isfinite(result.thrust)) and np.all(np.abs(result.thrust) <= 1.0)
    assert not result.feasible


def test_a_registered_allocator_works_by_name_with_create_and_batches():
    from allocators.base import Allocator, Plan, Solution

    class HalfPlan(Plan):
        def _solve(self, demand, box):
            return Solution(
                np.clip(0.5 * np.linalg.pinv(self.effective) @ demand, -1, 1), Outcome.UNSATURATED
            )

    class Half(Allocator):
        """Half the least-norm thrust (a test allocator)."""

        plan_type = HalfPlan

    with allocators.register("half-test", Half):
        allocator = allocators.create("half-test")
        assert allocator.method == "half-test" and "half-test" in allocators.names()
        np.testing.assert_allclose(
            allocator.allocate([0.2, 0, 0]).thrust, 0.5 * np.linalg.pinv(ODIN) @ [0.2, 0, 0]
        )
        assert len(allocator.allocate_many(np.zeros((3, 3)))) == 3
        with pytest.raises(OptionError, match="already registered"):
            allocators.register("half-test", Half)
    assert "half-test" not in allocators.names()


@pytest.mark.parametrize("name", SIX_BY_EIGHT)
def test_plan_thrust_equals_solve_thrust(name):
    plan = allocators.create(name, LAYOUTS["vectored-eight"]()).prepare([1, 1, 0.5, 1, 1, 0, 1, 1])
    for demand in _demands(5, 6, seed=7):
        np.testing.assert_array_equal(plan.thrust(demand), plan.solve(demand).thrust)


def test_status_says_when_an_unsaturated_answer_misses_the_demand():
    """Eq. 17 as printed solves B T = tau, not Eq. 16's B W T = tau: Table 1's answer is in bounds but
    misses the demand, and the display text says so (the fields stay the method's own verdict)."""
    result = allocators.create("wpinv-eq17").allocate([0.41, 0.35, 0.27], [0.5, 1, 1, 1])
    assert result.outcome is Outcome.UNSATURATED and not result.feasible
    assert result.status == "unsaturated, demand not met"
    met = allocators.create("wpinv").allocate([0.1, 0.1, 0.05])
    assert met.feasible and met.status == "unsaturated"


def test_rows_with_their_own_weights_get_the_oracles_minimum_utilisation():
    """Odin's rows with their own weights (the tables, allocators.kernel_map) against the independent LP,
    asymmetric bounds."""
    lower, upper = np.array([-0.8, -0.6, -0.9, -0.7]), np.ones(4)
    rng = np.random.default_rng(9)
    demands, weights = rng.uniform(-0.5, 0.5, size=(200, 3)), rng.uniform(0.2, 1.0, size=(200, 4))
    batch = allocators.create("linf", bounds=(lower, upper)).allocate_many(demands, weights)
    for row in range(0, 200, 5):
        optimum = utilisation_lp(ODIN * weights[row], demands[row], lower, upper)
        used = np.max(np.maximum(batch.thrust[row] / upper, batch.thrust[row] / lower))
        assert used == pytest.approx(min(optimum, 1.0), abs=1e-9)
        if optimum <= 1.0:
            np.testing.assert_allclose(batch.achieved[row], demands[row], atol=1e-9)
        else:
            assert batch[row].outcome is Outcome.DIRECTION_PRESERVED


def test_the_fast_allocation_constructor_equals_the_dataclass_one():
    import dataclasses

    from allocators.results import Allocation

    fast = allocators.create("linf").allocate([0.41, 0.35, 0.27], [0.5, 1, 1, 1])
    values = {f.name: getattr(fast, f.name) for f in dataclasses.fields(Allocation)}
    assert Allocation.assemble({}, **values) == Allocation(**values) == fast
    assert set(vars(fast)) >= set(values)  # every field was given
    with pytest.raises(dataclasses.FrozenInstanceError):
        fast.thrust = np.zeros(4)
