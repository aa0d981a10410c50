"""The exact map over the flat tables (allocators.kernel, kernel_numba, kernel_map) against independent LPs.

Every layout: t* to 1e-9 against scipy's HiGHS (tests/oracles.py), achieved = demand when attainable and
Durham's lambda times the demand when not, with random, dead and per-row weights and asymmetric bounds;
the compiled kernel equal to the numpy one; and the linf defects of issue 16 as regression tests.
"""

from __future__ import annotations

import os
import signal

import numpy as np
import pytest

import allocators
from allocators import Outcome, kernel, kernel_map, kernel_numba
from allocators.exact import utilisation
from tests.oracles import distinct_hyperplanes, durham_lambda, lexicographic_minimax, utilisation_lp
from tests.test_exact import GENERIC_SIX_EIGHT, HEAVY
from tests.test_exact import LAYOUTS as EXACT_LAYOUTS

#: ArduSub's SUB_FRAME_VECTORED_6DOF_90DEG mixing factors (ArduPilot libraries/AP_Motors/AP_Motors6DOF.cpp,
#: add_motor_raw_6dof(motor, roll, pitch, yaw, throttle, forward, lateral)): one column per motor, rows
#: roll, pitch, yaw, throttle, forward, lateral. Motors 4 and 5 are identical (both lateral).
NINETY = np.array(
    [
        [1, 1, 0, 1, 0, 0],
        [0, 0, 1, 0, 1, 0],
        [1, -1, 0, 1, 0, 0],
        [0, 0, 0, 0, 0, 1],
        [0, 0, 0, 0, 0, 1],
        [-1, 1, 0, 1, 0, 0],
        [0, 0, -1, 0, 1, 0],
        [-1, -1, 0, 1, 0, 0],
    ],
    dtype=float,
).T
#: ArduSub's SUB_FRAME_VECTORED (the BlueROV2, 6 motors; same source), rows roll, yaw, throttle, forward,
#: lateral (its pitch factors are all zero): 5 x 6.
BLUEROV2 = np.array(
    [
        [0, 1, 0, -1, 1],
        [0, -1, 0, -1, -1],
        [0, -1, 0, 1, 1],
        [0, 1, 0, 1, -1],
        [1, 0, -1, 0, 0],
        [-1, 0, -1, 0, 0],
    ],
    dtype=float,
).T
#: ArduSub's SimpleROV default mixing (same source), rows yaw, throttle, forward, lateral: 4 x 5. Motor 5
#: (lateral only) has a zero entry in the 1-D null space: the case linf.line_optimum got wrong.
SIMPLEROV = np.array(
    [[-1, 0, 1, 0], [1, 0, 1, 0], [0, -1, 0, 0], [0, -1, 0, 0], [0, 0, 0, 1]],
    dtype=float,
).T

LAYOUTS = {
    **EXACT_LAYOUTS,  # Odin, planar-six, vectored-eight, the Heavy, repeated-parallel
    "generic-6x8": GENERIC_SIX_EIGHT,
    "vectored-6dof-90deg": NINETY,
    "bluerov2-5x6": BLUEROV2,
    "simplerov-4x5": SIMPLEROV,
    "random-6x12": np.random.default_rng(12).normal(size=(6, 12)),
}


def _case(b: np.ndarray, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Random weights (one thruster dead on odd seeds, unless that loses a DOF) and asymmetric bounds."""
    rng = np.random.default_rng(seed)
    m = b.shape[1]
    weights = rng.uniform(0.3, 1.0, size=m)
    if seed % 2:
        for dead in rng.permutation(m):
            trial = weights.copy()
            trial[dead] = 0.0
            if np.linalg.matrix_rank(b * trial) == b.shape[0]:
                weights = trial
                break
    upper = rng.uniform(0.5, 1.5, size=m)
    lower = -rng.uniform(0.5, 1.5, size=m)
    return weights, lower, upper


def _demands(b: np.ndarray, weights: np.ndarray, lower, upper, rng, count: int) -> np.ndarray:
    """Images of box points scaled 0.2-2 (attainable and not) and random directions."""
    thrust = rng.uniform(lower, upper, size=(count, b.shape[1]))
    demands = (thrust @ (b * weights).T) * rng.uniform(0.2, 2.0, size=(count, 1))
    demands[::3] = rng.normal(size=(demands[::3].shape[0], b.shape[0]))
    return demands


def _assert_exact(b, weights, lower, upper, demand, thrust) -> None:
    """u(T) = min(t*, 1) to 1e-9; A T = tau when attainable, else A T = lambda tau (Durham's lambda)."""
    a = b * weights
    optimum = utilisation_lp(a, demand, lower, upper)
    assert np.all(np.isfinite(thrust)) and np.all(thrust >= lower) and np.all(thrust <= upper)
    assert utilisation(thrust, lower, upper) == pytest.approx(min(optimum, 1.0), abs=1e-9)
    assert np.all(thrust[weights == 0.0] == 0.0)
    scale = 1.0 if optimum <= 1.0 else durham_lambda(a, demand, lower, upper)
    np.testing.assert_allclose(a @ thrust, scale * demand, atol=1e-9 * max(1.0, np.abs(demand).max()))


@pytest.mark.parametrize("name", sorted(LAYOUTS))
def test_allocate_is_exact_on_every_layout_with_random_dead_weights_and_asymmetric_bounds(name):
    b = LAYOUTS[name]
    rng = np.random.default_rng(1)
    for seed in range(2):
        weights, lower, upper = _case(b, seed)
        linf = allocators.create("linf", b, bounds=(lower, upper))
        for demand in _demands(b, weights, lower, upper, rng, 12):
            result = linf.allocate(demand, weights)
            _assert_exact(b, weights, lower, upper, demand, result.thrust)
            assert result.fallback is None


@pytest.mark.parametrize("name", sorted(LAYOUTS))
def test_allocate_many_with_per_row_weights_is_exact_on_every_layout(name):
    b = LAYOUTS[name]
    rng = np.random.default_rng(2)
    _, lower, upper = _case(b, 0)
    rows = [_case(b, seed)[0] for seed in range(20)]
    weights = np.array(rows)
    demands = np.concatenate([_demands(b, w, lower, upper, rng, 1) for w in rows])
    batch = allocators.create("linf", b, bounds=(lower, upper)).allocate_many(demands, weights)
    for row in range(len(rows)):
        _assert_exact(b, weights[row], lower, upper, demands[row], batch.thrust[row])
    optima = [utilisation_lp(b * w, d, lower, upper) for w, d in zip(rows, demands, strict=True)]
    attainable = np.array(optima) <= 1 - 1e-9
    assert np.all(batch.feasible[attainable])
    assert np.all(batch.outcome[attainable] == Outcome.OPTIMAL)


@pytest.mark.parametrize("name", sorted(LAYOUTS))
def test_shared_weight_batches_equal_single_calls(name):
    b = LAYOUTS[name]
    weights, lower, upper = _case(b, 3)
    demands = _demands(b, weights, lower, upper, np.random.default_rng(3), 300)
    linf = allocators.create("linf", b, bounds=(lower, upper))
    batch = linf.allocate_many(demands, weights)
    plan = linf.prepare(weights)
    single = np.array([plan.thrust(d) for d in demands])
    np.testing.assert_allclose(batch.thrust, single, atol=1e-12)


@pytest.mark.slow
@pytest.mark.parametrize("m", [16, 20, 24])
def test_random_six_dof_layouts_up_to_24_thrusters_are_exact(m):
    b = np.random.default_rng(m).normal(size=(6, m))
    rng = np.random.default_rng(4)
    for seed in range(2):
        weights, lower, upper = _case(b, seed)
        linf = allocators.create("linf", b, bounds=(lower, upper))
        for demand in _demands(b, weights, lower, upper, rng, 6):
            _assert_exact(b, weights, lower, upper, demand, linf.allocate(demand, weights).thrust)


@pytest.mark.parametrize("name", ["heavy", "vectored-eight", "repeated-parallel", "vectored-6dof-90deg"])
def test_degenerate_layouts_get_the_lexicographic_minimax_thrust_with_dead_thrusters_too(name):
    """The nested levels make the answer the lexicographic optimum (the successive-LP oracle), for
    healthy and partly dead weights alike."""
    b = LAYOUTS[name]
    rng = np.random.default_rng(11)
    for seed in (0, 1):
        weights, lower, upper = _case(b, seed)
        plan = allocators.create("linf", b, bounds=(lower, upper)).prepare(weights)
        a = b * weights
        for tau in _demands(b, weights, lower, upper, rng, 3):
            tau = tau * min(1.0, 0.95 / utilisation_lp(a, tau, lower, upper))  # attainable: unscaled
            np.testing.assert_allclose(
                plan.thrust(tau), lexicographic_minimax(a, tau, lower, upper), atol=1e-7
            )


# ----------------------------------------------------------------------------------- the tables themselves


@pytest.mark.parametrize("name", ["odin", "planar-six", "generic-6x8", "vectored-eight", "heavy"])
def test_level_zero_has_one_plane_per_distinct_hyperplane_of_the_brute_force_count(name):
    b = LAYOUTS[name]
    tables = kernel.flat_tables(b)
    p0, p1 = tables.level_planes[0]
    assert p1 - p0 == distinct_hyperplanes(b)


@pytest.mark.parametrize("name", sorted(LAYOUTS))
def test_tables_link_every_degenerate_plane_to_a_level_one_dimension_down_over_its_columns(name):
    t = kernel.flat_tables(LAYOUTS[name])
    for level in range(t.levels):
        p0, p1 = t.level_planes[level]
        c0, c1 = t.level_columns[level]
        for p in range(p0, p1):
            inside = t.columns[c0:c1][t.in_plane[p, : c1 - c0]]
            link = t.child[p]
            if link < 0:
                assert inside.size == t.level_dim[level] - 1
            else:
                assert t.level_dim[link] == t.level_dim[level] - 1
                q0, q1 = t.level_columns[link]
                np.testing.assert_array_equal(t.columns[q0:q1], inside)
    for array in (t.normal, t.solve, t.columns, t.child, t.vectors):
        assert not array.flags.writeable


def test_a_fresh_weight_vector_derives_offsets_without_rebuilding_the_tables(monkeypatch):
    linf = allocators.create("linf", HEAVY)
    linf.prepare(np.ones(8)).thrust(np.full(6, 0.1))
    built = []
    monkeypatch.setattr(kernel, "flat_tables", lambda b: built.append(b))
    monkeypatch.setattr(allocators.exact.ExactMap, "build", lambda *args: built.append(args))
    rng = np.random.default_rng(5)
    for _ in range(5):
        weights = rng.uniform(0.2, 1.0, size=8)
        demand = rng.normal(size=6) * 0.2
        _assert_exact(HEAVY, weights, -np.ones(8), np.ones(8), demand, linf.prepare(weights).thrust(demand))
    assert built == []


# ------------------------------------------------------------------------------------- compiled = numpy


@pytest.mark.parametrize("name", sorted(LAYOUTS))
def test_numpy_plans_equal_the_reference_descent_of_the_tables(name, monkeypatch):
    """The numpy plans' composed maps (LazyMap, composed) against kernel.evaluate, twice over the same
    demands (the second time along maps already built)."""
    monkeypatch.setattr(kernel_map, "COMPILED", False)
    b = LAYOUTS[name]
    weights, lower, upper = _case(b, 1)
    table_map = kernel_map.weighted_map(b, weights, lower, upper)
    assert isinstance(table_map, kernel_map.TableMap)
    demands = _demands(b, weights, lower, upper, np.random.default_rng(12), 100)
    tables, offsets, live = table_map.structure.tables, table_map.offsets, table_map.weights
    reference = [kernel.evaluate(tables, offsets, live, lower, upper, d) for d in demands]
    for _ in range(2):
        for demand, (thrust, optimum) in zip(demands, reference, strict=True):
            got, t = table_map.solve(demand)
            np.testing.assert_allclose(got, thrust, atol=1e-12)
            assert t == pytest.approx(optimum, rel=1e-12)


@pytest.mark.skipif(not kernel_numba.AVAILABLE, reason="numba is not installed (the [numba] extra)")
@pytest.mark.parametrize("name", sorted(LAYOUTS))
def test_compiled_kernel_equals_the_numpy_kernel(name, monkeypatch):
    b = LAYOUTS[name]
    weights, lower, upper = _case(b, 1)
    rng = np.random.default_rng(6)
    demands = _demands(b, weights, lower, upper, rng, 200)
    per_row = np.array([_case(b, seed)[0] for seed in range(200)])
    answers = {}
    for compiled in (True, False):
        monkeypatch.setattr(kernel_map, "COMPILED", compiled)
        linf = allocators.create("linf", b, bounds=(lower, upper))
        plan = linf.prepare(weights)
        answers[compiled] = (
            np.array([plan.thrust(d) for d in demands]),
            linf.allocate_many(demands, weights).thrust,
            linf.allocate_many(demands, per_row).thrust,
        )
    for fast, slow in zip(answers[True], answers[False], strict=True):
        np.testing.assert_allclose(fast, slow, atol=1e-12)


@pytest.mark.skipif(not kernel_numba.AVAILABLE, reason="numba is not installed (the [numba] extra)")
def test_the_compiled_kernel_walks_large_non_degenerate_layouts_and_scans_degenerate_ones():
    """random-6x12 (792 planes) takes the facet walk, so the equality test above covers it."""
    walking = {}
    for name in ("random-6x12", "heavy", "odin"):
        ones = np.ones(LAYOUTS[name].shape[1])
        structure = kernel.structure(LAYOUTS[name], -ones, ones)
        ints, _ = kernel_numba.pack(structure.tables, structure.support)
        walking[name] = bool(ints[kernel_numba._WALK] > 0)
    assert walking == {"random-6x12": True, "heavy": False, "odin": False}


# ------------------------------------------------------------------------- issue 16's linf regressions


@pytest.mark.parametrize("name", ["bluerov2-5x6", "simplerov-4x5"])
def test_per_row_weights_on_ardusub_layouts_reach_the_optimum(name):
    """linf.line_optimum missed t* on 72/400 and 126/400 rows here, labelled OPTIMAL."""
    b = LAYOUTS[name]
    rng = np.random.default_rng(7)
    weights = rng.uniform(0.2, 1.0, size=(200, b.shape[1]))
    demands = rng.uniform(-0.6, 0.6, size=(200, b.shape[0]))
    batch = allocators.create("linf", b).allocate_many(demands, weights)
    ones = np.ones(b.shape[1])
    for row in range(200):
        _assert_exact(b, weights[row], -ones, ones, demands[row], batch.thrust[row])


def test_largest_floats_with_a_lost_dof_give_a_bounded_thrust_on_odin():
    """Was -2.78e83 labelled OPTIMAL (bounded plans skip the safety net's check)."""
    lower = np.array([-0.58, -1.11, -1.44, -1.48])
    upper = np.array([1.23, 1.37, 0.93, 1.11])
    big = np.finfo(float).max
    linf = allocators.create("linf", bounds=(lower, upper))
    for demand in ([-0.163, -big, big], [big, -big, big], [0.0, big, 0.0]):
        for thrust in (
            linf.allocate(demand, [1, 0, 0, 1]).thrust,
            linf.allocate_many(np.array([demand]), [1, 0, 0, 1]).thrust[0],
            linf.prepare([1, 0, 0, 1]).thrust(np.array(demand)),
        ):
            assert np.all(np.isfinite(thrust)) and np.all(thrust >= lower) and np.all(thrust <= upper)


@pytest.mark.parametrize("compiled", [True, False])
@pytest.mark.parametrize("name", ["odin", "vectored-6dof-90deg", "heavy"])
def test_huge_demands_give_the_direction_preserved_answer_of_their_direction(name, compiled, monkeypatch):
    """plan.thrust gave NaN for [1e308] * 3 on Odin; the 90-degree frame raised at |tau| >= 1e20."""
    if compiled and not kernel_numba.AVAILABLE:
        pytest.skip("numba is not installed (the [numba] extra)")
    monkeypatch.setattr(kernel_map, "COMPILED", compiled)
    b = LAYOUTS[name]
    linf = allocators.create("linf", b)
    plan = linf.prepare()
    direction = np.random.default_rng(8).normal(size=b.shape[0])
    expected = linf.allocate(direction * 1e3).thrust
    for scale in (1e20, 1e100, 1e308):
        demand = direction / np.abs(direction).max() * scale
        for thrust in (
            plan.thrust(demand),
            plan.solve(demand).thrust,
            linf.allocate(demand).thrust,
            linf.allocate_many(np.array([demand, -demand])).thrust[0],
        ):
            np.testing.assert_allclose(thrust, expected, atol=1e-9)
    assert np.all(np.isfinite(allocators.create("linf").prepare().thrust(np.full(3, 1e308))))


def test_a_box_equal_to_the_static_bounds_keeps_the_controllable_part_answer():
    """With a lost DOF, a per-call box equal to the static bounds switched linf to an L1 least residual."""
    weights = np.array([0.0, 1.0, 0.0, 0.7])
    linf = allocators.create("linf")
    rng = np.random.default_rng(9)
    for demand in rng.uniform(-0.4, 0.4, size=(10, 3)):
        free = linf.allocate(demand, weights)
        boxed = linf.allocate(demand, weights, lower=-np.ones(4), upper=np.ones(4))
        np.testing.assert_allclose(boxed.thrust, free.thrust, atol=1e-9)
        assert boxed.outcome is free.outcome


def test_a_box_with_a_lost_dof_delivers_the_controllable_part_where_the_box_allows():
    weights = np.array([0.0, 1.0, 0.0, 0.7])
    linf = allocators.create("linf")
    demand = np.array([0.1, -0.05, 0.02])
    free = linf.allocate(demand, weights)
    boxed = linf.allocate(demand, weights, lower=-0.9 * np.ones(4), upper=0.9 * np.ones(4))
    np.testing.assert_allclose(boxed.achieved, free.achieved, atol=1e-9)
    assert boxed.outcome is Outcome.OPTIMAL


@pytest.mark.parametrize("compiled", [True, False])
def test_plan_thrust_names_a_non_finite_demand_and_fills_any_out_array(compiled, monkeypatch):
    if compiled and not kernel_numba.AVAILABLE:
        pytest.skip("numba is not installed (the [numba] extra)")
    monkeypatch.setattr(kernel_map, "COMPILED", compiled)
    plan = allocators.create("linf", HEAVY).prepare(np.r_[0.5, np.ones(7)])
    for bad in ([np.nan, 0, 0, 0, 0, 0], [0, 0, np.inf, 0, 0, 0]):
        with pytest.raises(allocators.NonFiniteError, match="NaN or infinity"):
            plan.thrust(np.array(bad, dtype=float))
    with pytest.raises(allocators.ShapeError):
        plan.thrust(np.zeros(5))
    demand = np.array([0.1, -0.2, 0.05, 0.0, 0.1, -0.1])
    expected = plan.solve(demand).thrust
    for out in (np.empty(8), np.empty(8, dtype=np.float32), np.empty((8, 2))[:, 0]):
        returned = plan.thrust(demand, out=out)
        assert returned is out
        np.testing.assert_allclose(out, expected, atol=1e-6 if out.dtype == np.float32 else 1e-15)


def test_eight_threads_deriving_plans_at_once_answer_as_one_thread_does(monkeypatch):
    """Fresh caches, so the threads race to build the tables, the structure and the facet masks."""
    from collections import OrderedDict
    from concurrent.futures import ThreadPoolExecutor

    rng = np.random.default_rng(10)
    weights = rng.uniform(0.2, 1.0, size=(8, 16, 8))
    weights[:, ::4, 2] = 0.0  # a dead thruster in some: a second facet mask
    demands = rng.uniform(-0.5, 0.5, size=(16, 6))

    def answers(chunk: np.ndarray) -> np.ndarray:
        linf = allocators.create("linf", HEAVY)
        return np.array([linf.prepare(w).thrust(d) for w, d in zip(chunk, demands, strict=True)])

    for name in ("_TABLES", "_STRUCTURES"):
        monkeypatch.setattr(kernel, name, OrderedDict())
    with ThreadPoolExecutor(8) as pool:
        parallel = list(pool.map(answers, weights))
    for chunk, result in zip(weights, parallel, strict=True):
        np.testing.assert_allclose(result, answers(chunk), rtol=0, atol=1e-15)


def test_an_effectiveness_short_of_rank_falls_back_to_the_range_map():
    """B whose columns do not span its rows has no tables: plans use ExactMap in the range (found by the
    property test: a repeated column in a 3 x 3)."""
    b = np.array([[0.14, 0.14, 0.72], [0.18, 0.18, 0.63], [0.39, 0.39, -0.21]])
    b[:, 1] = b[:, 0]
    linf = allocators.create("linf", b)
    demand = np.array([0.1, 0.1, 0.1])
    result = linf.allocate(demand)
    assert isinstance(linf.prepare().map, allocators.exact.ExactMap) and result.rank_deficient
    assert np.all(np.isfinite(result.thrust)) and np.all(np.abs(result.thrust) <= 1.0)


# ------------------------------------------------------------ the checks fused into the compiled calls


ODIN = allocators.ODIN_EFFECTIVENESS


def _linf_plan(b: np.ndarray) -> tuple[allocators.Allocator, allocators.base.Plan]:
    linf = allocators.create("linf", b)
    return linf, linf._plans(linf._healthy)


@pytest.mark.skipif(not kernel_numba.AVAILABLE, reason="numba is not installed (the [numba] extra)")
def test_the_compiled_kernel_flags_a_thrust_outside_its_bounds():
    """A plan array whose bounds for thruster 0 leave no interval (lower > upper): the kernel's clip
    cannot land inside, and its check says so (UNSAFE, code UNSAFE_CODE) instead of passing it on."""
    _, plan = _linf_plan(HEAVY)
    table_map = plan.map
    broken = table_map._plan.copy()
    broken[0] = table_map.upper[0] + 0.5  # lower_0 above upper_0
    demand = np.array([0.3, -0.2, 0.1, 0.05, 0.2, -0.1])
    out = np.empty(8)
    assert kernel_numba._into(table_map._kernel.ints, table_map._kernel.floats, broken, demand, out) < 0.0
    _, codes, failed = table_map._kernel.batch(broken, table_map.weights, np.array([demand, demand]))
    assert failed == 2 and codes.tolist() == [kernel.UNSAFE_CODE] * 2
    _, fine, none = table_map._kernel.batch(table_map._plan, table_map.weights, np.array([demand]))
    assert none == 0 and fine[0] == Outcome.OPTIMAL


@pytest.mark.skipif(not kernel_numba.AVAILABLE, reason="numba is not installed (the [numba] extra)")
@pytest.mark.parametrize(("written", "reason"), [(np.nan, "NON_FINITE"), (2.0, "OUT_OF_BOUNDS")])
def test_a_checked_call_whose_kernel_fails_its_check_is_answered_by_the_net(written, reason):
    """allocate()'s one compiled call: a kernel that writes a bad thrust and says so (UNSAFE) hands the
    demand to the safety net, which answers exactly and records why."""
    linf, plan = _linf_plan(ODIN)
    demand = np.array([0.41, 0.35, 0.27])
    expected = linf.allocate(demand).thrust

    def failing(tau: np.ndarray, out: np.ndarray) -> float:
        out[:] = written
        return kernel_numba.UNSAFE

    object.__setattr__(plan, "_into", failing)
    result = linf.allocate(demand)
    assert result.rescue is allocators.Rescue[reason] and "safety net" in result.status
    np.testing.assert_allclose(result.thrust, expected, atol=1e-12)
    np.testing.assert_allclose(result.achieved, demand, atol=1e-9)


def test_a_batch_row_that_fails_the_check_is_answered_by_the_net_and_the_rest_are_kept(monkeypatch):
    """The coded batch: the row flagged UNSAFE_CODE (here a NaN row) goes to the net, the others keep the
    kernel's thrust and share read-only bookkeeping arrays."""
    linf, plan = _linf_plan(ODIN)
    demands = np.array([[0.41, 0.35, 0.27], [0.2, -0.1, 0.05], [3.0, 2.0, -1.0]])
    expected = linf.allocate_many(demands)
    assert not expected.rescued.any() and not expected.fallback.flags.writeable
    table_map = plan.map
    solve_codes = table_map.solve_codes

    def nan_row(taus: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        thrust, found = solve_codes(taus)
        thrust[1] = np.nan
        optimum = np.where(found == Outcome.DIRECTION_PRESERVED, 2.0, 0.5)  # t* > 1 where it was
        return thrust, kernel_map.codes(thrust, optimum, table_map.lower, table_map.upper)

    monkeypatch.setattr(table_map, "solve_codes", nan_row)
    batch = linf.allocate_many(demands)
    assert batch.rescue.tolist() == [
        allocators.Rescue.NONE,
        allocators.Rescue.NON_FINITE,
        allocators.Rescue.NONE,
    ]
    np.testing.assert_allclose(batch.thrust, expected.thrust, atol=1e-12)
    assert batch[2].outcome is Outcome.DIRECTION_PRESERVED


@pytest.mark.skipif(not kernel_numba.AVAILABLE, reason="numba is not installed (the [numba] extra)")
@pytest.mark.parametrize("name", ["odin", "generic-6x8", "heavy", "random-6x12"])
def test_batches_spread_over_threads_equal_the_single_thread_kernel(name, monkeypatch):
    """With more than one thread, batches of at least two chunks are spread over them (the tree kernel on
    odin, generic-6x8 and the Heavy, the walking tables kernel on random-6x12): the same rows as the
    one-thread tables kernel; rows with their own weights too, in their own (smaller) chunks."""
    monkeypatch.setattr(kernel_numba, "CHUNK_ROWS", 1000)
    b = LAYOUTS[name]
    weights, lower, upper = _case(b, 3)
    rng = np.random.default_rng(4)
    rows = 5 * kernel_numba.CHUNK_ROWS + 17
    demands = _demands(b, weights, lower, upper, rng, rows)
    linf = allocators.create("linf", b, bounds=(lower, upper))
    monkeypatch.setattr(kernel_numba, "threads", lambda: 1)
    one, optimum = linf.prepare(weights).map.solve_many(demands)  # the tables kernel on this thread
    monkeypatch.setattr(kernel_numba, "threads", lambda: 3)
    calls = []
    submit = kernel_numba.ThreadPoolExecutor.submit
    monkeypatch.setattr(
        kernel_numba.ThreadPoolExecutor, "submit", lambda pool, *a: calls.append(a[-1]) or submit(pool, *a)
    )
    spread = linf.allocate_many(demands, weights)
    assert len(calls) == 6 and calls[-1] == rows
    np.testing.assert_allclose(spread.thrust, one, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(spread.outcome, np.where(optimum > 1.0, 4, 0))
    per_row = rng.uniform(0.3, 1.0, size=(rows, b.shape[1]))
    monkeypatch.setattr(kernel_numba, "OWN_WEIGHTS_CHUNK_ROWS", 700)
    calls.clear()
    many = linf.allocate_many(demands, per_row)
    assert len(calls) == 8 and calls[-1] == rows  # ceil(5017 / 700) chunks of rows with their own weights
    for row in range(0, rows, 1009):
        np.testing.assert_allclose(
            many.thrust[row], linf.prepare(per_row[row]).thrust(demands[row]), atol=1e-12
        )


@pytest.mark.skipif(not kernel_numba.AVAILABLE, reason="numba is not installed (the [numba] extra)")
@pytest.mark.parametrize("name", sorted(LAYOUTS))
def test_the_composed_tree_equals_the_numpy_kernel_with_dead_weights_and_asymmetric_bounds(name, monkeypatch):
    """Batches of at least as many rows as the tree has leaves go through the plan's composed tree (every
    layout but the walking random-6x12 and the 90-degree frame, whose maps exceed TREE_ENTRIES): the same
    thrust and codes as the numpy kernel, zero rows and huge rows included."""
    b = LAYOUTS[name]
    structure = kernel.structure(b, -np.ones(b.shape[1]), np.ones(b.shape[1]))
    compiled = kernel_numba.Compiled(structure.tables, structure.support)
    assert compiled.composes == (name not in ("random-6x12", "vectored-6dof-90deg"))
    rows = max(compiled.tree_size[2], 400)
    for seed in (1, 2):  # seed 1 kills a thruster where that keeps every DOF
        weights, lower, upper = _case(b, seed)
        demands = _demands(b, weights, lower, upper, np.random.default_rng(seed), rows)
        demands[0], demands[1] = 0.0, 1e200 * demands[2]
        answers = {}
        for compiled_path in (True, False):
            monkeypatch.setattr(kernel_map, "COMPILED", compiled_path)
            linf = allocators.create("linf", b, bounds=(lower, upper))
            batch = linf.allocate_many(demands, weights)
            answers[compiled_path] = batch.thrust, batch.outcome
            if compiled_path:
                table_map = linf._plans(weights).map  # the plan the batch used
                assert (table_map.__dict__.get("_tree") is not None) == compiled.composes
        np.testing.assert_allclose(answers[True][0], answers[False][0], atol=1e-12)
        np.testing.assert_array_equal(answers[True][1], answers[False][1])
        for row in range(0, rows, max(rows // 6, 1)):
            _assert_exact(b, weights, lower, upper, demands[row], answers[True][0][row])


@pytest.mark.skipif(not kernel_numba.AVAILABLE or not hasattr(os, "fork"), reason="numba and os.fork")
def test_a_process_forked_after_a_threaded_batch_spreads_its_own_batches(monkeypatch):
    """The pool's threads do not survive a fork: the child makes its own pool instead of waiting forever
    on the parent's (the child is killed after 60 s if it hangs)."""
    monkeypatch.setattr(kernel_numba, "threads", lambda: 2)
    monkeypatch.setattr(kernel_numba, "CHUNK_ROWS", 1000)
    linf = allocators.create("linf", ODIN)
    demands = np.random.default_rng(8).uniform(-0.6, 0.6, size=(5000, 3))
    expected = linf.allocate_many(demands).thrust
    assert kernel_numba._POOL
    child = os.fork()
    if child == 0:  # pragma: no cover - the child process
        signal.alarm(60)
        os._exit(0 if np.allclose(linf.allocate_many(demands).thrust, expected, rtol=0, atol=1e-15) else 3)
    _, status = os.waitpid(child, 0)
    assert os.WIFEXITED(status) and os.WEXITSTATUS(status) == 0
