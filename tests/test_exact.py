"""allocators.exact against independent LP oracles: t*, thrust, direction preservation, faults, facets."""

from __future__ import annotations

import itertools
from math import comb

import numpy as np
import pytest
from scipy.spatial import ConvexHull

from allocators.exact import (
    MAX_FACETS,
    Attainable,
    BoundsError,
    ExactMap,
    LayoutError,
    attainable,
    direction_preserving,
    linf_lp,
    utilisation,
)
from allocators.odin import ODIN_EFFECTIVENESS
from plant import layouts
from tests.oracles import (
    box_utilisation_bisection,
    distinct_hyperplanes,
    durham_lambda,
    least_l1_residual,
    lexicographic_minimax,
    utilisation_lp,
)

#: ArduSub's "vectored 6DOF" mixing layout (AP_Motors6DOF, SUB_FRAME_VECTORED_6DOF: the BlueROV2 Heavy),
#: rows X (forward), Y (lateral), Z (climb), K (roll), M (pitch), N (yaw); motors 1-4 horizontal, 5-8
#: vertical; each row normalised by its l1 norm (Eq. 11). Parallel-in-pairs: every facet is degenerate.
HEAVY = 0.25 * np.array(
    [
        [-1, -1, 1, 1, 0, 0, 0, 0],
        [1, -1, 1, -1, 0, 0, 0, 0],
        [0, 0, 0, 0, -1, -1, -1, -1],
        [0, 0, 0, 0, 1, -1, 1, -1],
        [0, 0, 0, 0, -1, -1, 1, 1],
        [1, -1, -1, 1, 0, 0, 0, 0],
    ],
    dtype=float,
)
#: Odin with a repeated column (thruster 4 = thruster 0) and an anti-parallel one (thruster 5 = -0.5 a_1).
REPEATED_PARALLEL = np.c_[ODIN_EFFECTIVENESS, ODIN_EFFECTIVENESS[:, 0], -0.5 * ODIN_EFFECTIVENESS[:, 1]]
GENERIC_SIX_EIGHT = np.random.default_rng(42).normal(size=(6, 8))

LAYOUTS = {
    "odin": ODIN_EFFECTIVENESS,
    "planar-six": layouts.planar_six(),
    "vectored-eight": layouts.vectored_eight(),
    "heavy": HEAVY,
    "repeated-parallel": REPEATED_PARALLEL,
}

#: Table 1 and 2 of the paper (tests/test_paper_tables.py): W, tau, the QPSO column and t*.
TABLES = [
    ([0.5, 1, 1, 1], [0.41, 0.35, 0.27], [0.8267, 0.6933, 0.5333, -0.8267], 0.826667),
    ([1, 0.75, 0.5, 1], [0.4, 0.3, 0.2], [0.2, 0.8, 0.8, -0.8], 0.8),
]


def _scenario(b: np.ndarray, rng: np.random.Generator, index: int) -> tuple[np.ndarray, ...]:
    """Random weights (partial faults, sometimes one dead thruster) and asymmetric bounds."""
    m = b.shape[1]
    weights = rng.uniform(0.3, 1.0, size=m)
    if index % 3:
        weights[rng.integers(m)] = 0.0
    upper = rng.uniform(0.5, 1.5, size=m)
    lower = -0.8 * upper if index % 2 else -rng.uniform(0.5, 1.5, size=m)
    return weights, lower, upper


def _demands(a: np.ndarray, lower: np.ndarray, upper: np.ndarray, rng: np.random.Generator, count: int):
    """Demands A T0 for T0 in the box, times 0.2 to 2 (attainable and not), and random directions."""
    thrust = rng.uniform(lower, upper, size=(count, a.shape[1]))
    demands = (thrust @ a.T) * rng.uniform(0.2, 2.0, size=(count, 1))
    demands[::4] = rng.normal(size=(demands[::4].shape[0], a.shape[0])) * rng.uniform(0.05, 1.5)
    return demands


def _range_projector(a: np.ndarray) -> np.ndarray:
    """Orthogonal projector on range(a), by numpy's lstsq (independent of the package's SVD rule)."""
    return a @ np.linalg.lstsq(a, np.eye(a.shape[0]), rcond=1e-10)[0]


def _agreement_with_lp(name: str, scenarios: int, per_scenario: int) -> tuple[int, int]:
    """Check the map against the LP oracles on random faults, bounds and demands; (cases, attained)."""
    b = LAYOUTS[name]
    rng = np.random.default_rng(sum(map(ord, name)))
    cases = attained = 0
    for index in range(scenarios):
        weights, lower, upper = _scenario(b, rng, index)
        a = b * weights
        exact = ExactMap.build(b, weights, lower, upper)
        assert exact.explicit
        alive = weights > 0
        projector = _range_projector(a[:, alive])
        demands = _demands(a, lower, upper, rng, per_scenario) @ projector.T
        batch = exact.thrust_many(demands)
        for tau, rowwise in zip(demands, batch, strict=True):
            cases += 1
            optimum = utilisation_lp(a, tau, lower, upper)
            t = exact.optimum(tau)
            assert t == pytest.approx(optimum, rel=1e-9, abs=1e-12)
            thrust = exact.thrust(tau)
            np.testing.assert_allclose(rowwise, thrust, rtol=0, atol=1e-12)
            assert np.all(np.isfinite(thrust))
            assert np.all(thrust <= upper) and np.all(thrust >= lower)
            assert np.all(thrust[~alive] == 0.0)
            achieved = a @ thrust
            if optimum <= 1.0:
                attained += 1
                np.testing.assert_allclose(achieved, tau, rtol=0, atol=1e-9)
                assert utilisation(thrust, lower, upper) == pytest.approx(optimum, rel=1e-9, abs=1e-12)
            else:
                scale = durham_lambda(a, tau, lower, upper)
                assert scale == pytest.approx(1.0 / optimum, rel=1e-9)
                np.testing.assert_allclose(achieved, tau / optimum, rtol=0, atol=1e-9)
                assert utilisation(thrust, lower, upper) == pytest.approx(1.0, rel=1e-9)
    return cases, attained


@pytest.mark.slow  # 2000 cases per layout, minutes each on 2 cores; CI runs the 48-case form below, the fuzz
@pytest.mark.parametrize("name", sorted(LAYOUTS))  # profile (benchmarks.fuzz) 1e5 cases of every path
def test_map_agrees_with_independent_lp_on_random_faults_bounds_and_demands(name):
    cases, attained = _agreement_with_lp(name, 50, 40)
    assert cases == 2000 and 300 < attained < 1700


@pytest.mark.parametrize("name", sorted(LAYOUTS))
def test_map_agrees_with_independent_lp_on_a_few_faults_inside_and_beyond_the_attainable_set(name):
    """The same check on 6 scenarios of 8 demands (1, 2 and 3 of them with a dead thruster): seconds, so
    that CI and the mutation test (.ci/mutation.py, once per mutant) can run it."""
    cases, attained = _agreement_with_lp(name, 6, 8)
    assert cases == 48 and 0 < attained < 48


@pytest.mark.parametrize(("weights", "demand", "qpso", "optimum"), TABLES, ids=["table1", "table2"])
def test_paper_tables_qpso_column_and_optimum(weights, demand, qpso, optimum):
    exact = ExactMap.build(ODIN_EFFECTIVENESS, weights, -1.0, 1.0)
    thrust = exact.thrust(np.array(demand))
    np.testing.assert_allclose(thrust, qpso, atol=5e-5)
    assert exact.optimum(demand) == pytest.approx(optimum, abs=1e-6)
    np.testing.assert_allclose(ODIN_EFFECTIVENESS @ (np.array(weights) * thrust), demand, atol=1e-12)
    assert attainable(ODIN_EFFECTIVENESS, weights).gauge(demand) == pytest.approx(optimum, abs=1e-6)


@pytest.mark.parametrize(
    ("name", "cases"), [("repeated-parallel", 60), ("heavy", 30), ("vectored-eight", 20)]
)
def test_degenerate_faces_give_the_lexicographic_minimax_thrust(name, cases):
    """The free thrusters of a degenerate face get their own minimum utilisation, and so on down."""
    b = LAYOUTS[name]
    rng = np.random.default_rng(7)
    upper = rng.uniform(0.5, 1.5, size=b.shape[1])
    lower = -0.7 * upper
    exact = ExactMap.build(b, None, lower, upper)
    for tau in _demands(b, lower, upper, rng, cases):
        # inside the attainable set (by the oracle's t*), so the map's answer is the unscaled optimum
        tau = tau * min(1.0, 0.95 / utilisation_lp(b, tau, lower, upper))
        expected = lexicographic_minimax(b, tau, lower, upper)
        np.testing.assert_allclose(exact.thrust(tau), expected, atol=1e-7)


def test_lexicographic_split_between_identical_thrusters_follows_their_bounds():
    """Hand-derived: a_0 = a_4, so T_0 + T_4 is fixed and min max(T_0 / u_0, T_4 / u_4) puts T_i ∝ u_i."""
    b = REPEATED_PARALLEL[:, :5]
    upper = np.array([1.0, 1.0, 1.0, 1.0, 0.5])
    lower = -upper
    exact = ExactMap.build(b, None, lower, upper)
    for tau in np.random.default_rng(3).uniform(-0.3, 0.3, size=(200, 3)):
        thrust = exact.thrust(tau)
        np.testing.assert_allclose(b @ thrust, tau, atol=1e-12)
        assert thrust[0] == pytest.approx(2.0 * thrust[4], abs=1e-12)


def test_facet_counts_match_a_brute_force_count_of_distinct_planes():
    expected = {name: 2 * distinct_hyperplanes(b) for name, b in LAYOUTS.items()}
    expected["generic-6x8"] = 2 * distinct_hyperplanes(GENERIC_SIX_EIGHT)
    matrices = {**LAYOUTS, "generic-6x8": GENERIC_SIX_EIGHT}
    counts = {name: ExactMap.build(b).facet_count for name, b in matrices.items()}
    assert counts == expected
    assert counts["odin"] == 12 == 2 * comb(4, 2)
    assert counts["generic-6x8"] == 112 == 2 * comb(8, 5)
    assert counts["heavy"] < 112
    assert all(len(attainable(b).facets) == counts[name] for name, b in matrices.items())


@pytest.mark.parametrize("name", sorted(LAYOUTS))
def test_vertices_lie_on_the_boundary_and_are_images_of_box_corners(name):
    b = LAYOUTS[name]
    rng = np.random.default_rng(11)
    upper = rng.uniform(0.5, 1.5, size=b.shape[1])
    lower = -rng.uniform(0.5, 1.5, size=b.shape[1])
    zone = attainable(b, None, (lower, upper))
    vertices = zone.vertices()
    np.testing.assert_allclose(zone.gauge(vertices), 1.0, atol=1e-9)
    corners = np.array(list(itertools.product(*zip(lower, upper, strict=True)))) @ b.T
    distance = np.linalg.norm(vertices[:, None] - corners[None], axis=2).min(axis=1)
    assert distance.max() < 1e-12
    if b.shape[0] == 3:  # scipy's hull of every corner image: the same vertices
        hull = corners[ConvexHull(corners).vertices]
        assert len(hull) == len(vertices)
        assert np.linalg.norm(hull[:, None] - vertices[None], axis=2).min(axis=1).max() < 1e-12
    assert zone.contains(0.999 * vertices).all() and not zone.contains(1.001 * vertices).any()


def test_odin_zonotope_has_14_vertices():
    """4 generators in general position in R^3: 2 (C(3,0) + C(3,1) + C(3,2)) = 14 vertices."""
    assert attainable(ODIN_EFFECTIVENESS).vertices().shape == (14, 3)


def test_gauge_of_zero_is_zero_and_of_a_scalar_demand_is_a_float():
    zone = attainable(ODIN_EFFECTIVENESS)
    assert zone.gauge(np.zeros(3)) == 0.0
    assert isinstance(zone.gauge([0.1, 0.0, 0.0]), float)
    # hand-derived: tau = (1, 0, 0) needs T = (-1, 1, 1, -1) exactly (the X row of Eq. 12 sums |B_1i| = 1)
    assert zone.gauge([1.0, 0.0, 0.0]) == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize(
    ("bounds", "message"),
    [
        ((0.0, 1.0), "lower bound must be < 0"),
        ((-1.0, -0.5), "upper bound must be > 0"),
        ((-1.0, np.inf), "upper bound has non-finite"),
        ((np.nan, 1.0), "lower bound has non-finite"),
        ((-np.ones(3), 1.0), "lower bound must be a scalar or have shape (4,)"),
        ((-1.0,), "bounds must be a pair"),
    ],
)
def test_bad_bounds_raise_bounds_error_naming_the_problem(bounds, message):
    with pytest.raises(BoundsError, match=message.replace("(", r"\(").replace(")", r"\)")):
        attainable(ODIN_EFFECTIVENESS, None, bounds)
    if len(bounds) == 2:
        with pytest.raises(BoundsError, match="bound"):
            ExactMap.build(ODIN_EFFECTIVENESS, None, *bounds)


def test_bad_layouts_raise_layout_errors():
    assert issubclass(BoundsError, ValueError) and issubclass(LayoutError, ValueError)
    with pytest.raises(LayoutError, match="weights must have shape"):
        attainable(ODIN_EFFECTIVENESS, [1, 1, 1])
    with pytest.raises(LayoutError, match=r"weights must lie in \[0, 1\]"):
        ExactMap.build(ODIN_EFFECTIVENESS, [1, 1, 1, 2])
    with pytest.raises(LayoutError, match="k x m matrix"):
        attainable(np.ones(4))
    with pytest.raises(LayoutError, match="non-finite"):
        attainable(np.full((3, 4), np.nan))


def test_weights_killing_a_dof_give_infinite_gauge_off_the_range_and_deliver_the_projection():
    cases = [(ODIN_EFFECTIVENESS, np.array([0.0, 1.0, 0.0, 0.7])), (HEAVY, np.r_[np.ones(4), np.zeros(4)])]
    rng = np.random.default_rng(5)
    for b, weights in cases:
        a = b * weights
        exact = ExactMap.build(b, weights, -0.8, 1.0)
        zone = attainable(b, weights, (-0.8, 1.0))
        assert exact.rank_deficient and exact.explicit
        projector = _range_projector(a)
        demands = rng.normal(size=(200, b.shape[0])) * 0.3
        assert np.all(np.isinf(zone.gauge(demands)))
        inside = demands @ projector.T
        assert np.all(np.isfinite(zone.gauge(inside)))
        for tau, rowwise in zip(demands, exact.thrust_many(demands), strict=True):
            reachable = projector @ tau
            optimum = utilisation_lp(a, reachable, np.full(b.shape[1], -0.8), np.ones(b.shape[1]))
            thrust = exact.thrust(tau)
            np.testing.assert_allclose(rowwise, thrust, atol=1e-12)
            assert np.all(thrust[weights == 0] == 0.0)
            assert exact.optimum(tau) == pytest.approx(optimum, rel=1e-9)
            np.testing.assert_allclose(a @ thrust, reachable / max(1.0, optimum), atol=1e-9)


def test_all_thrusters_dead_gives_zero_thrust():
    exact = ExactMap.build(ODIN_EFFECTIVENESS, np.zeros(4))
    assert exact.rank_deficient
    np.testing.assert_array_equal(exact.thrust(np.array([0.1, 0.2, 0.3])), np.zeros(4))
    assert attainable(ODIN_EFFECTIVENESS, np.zeros(4)).gauge([0.1, 0, 0]) == np.inf


def test_direction_preserving_divides_by_utilisation_above_one():
    lower, upper = np.array([-0.5, -1.0]), np.array([1.0, 2.0])
    thrust = np.array([[2.0, 1.0], [-0.25, 1.0], [0.5, -3.0]])
    np.testing.assert_allclose(utilisation(thrust, lower, upper), [2.0, 0.5, 3.0])
    np.testing.assert_allclose(
        direction_preserving(thrust, lower, upper), [[1.0, 0.5], [-0.25, 1.0], [0.5 / 3, -1.0]]
    )
    np.testing.assert_allclose(direction_preserving(np.array([3.0, -3.0]), -1.0, 1.0), [1.0, -1.0])


def test_box_lp_excluding_zero_matches_bisection_and_least_residual_oracles():
    rng = np.random.default_rng(9)
    optimal = least = 0
    for b in (ODIN_EFFECTIVENESS, HEAVY):
        m = b.shape[1]
        upper = rng.uniform(0.6, 1.2, size=m)
        lower = -0.8 * upper
        for _ in range(12):
            previous = rng.uniform(0.4, 0.9, size=m) * rng.choice([-1, 1], size=m) * upper
            box_lower = np.clip(previous - 0.15, lower, upper)
            box_upper = np.clip(previous + 0.15, lower, upper)
            assert np.any((box_lower > 0) | (box_upper < 0))  # the box excludes zero
            inside = rng.uniform(box_lower, box_upper)
            for tau in (b @ inside, b @ inside + rng.normal(size=b.shape[0]) * 0.2):
                result = linf_lp(b, tau, lower, upper, box_lower, box_upper)
                assert result.ok
                assert np.all(result.thrust >= box_lower - 1e-9) and np.all(result.thrust <= box_upper + 1e-9)
                expected = box_utilisation_bisection(b, tau, lower, upper, box_lower, box_upper)
                if np.isfinite(expected):
                    optimal += 1
                    assert result.status == "optimal"
                    assert result.t == pytest.approx(expected, abs=1e-8)
                    np.testing.assert_allclose(result.residual, 0.0, atol=1e-9)
                else:
                    least += 1
                    assert result.status == "least-residual"
                    residual = least_l1_residual(b, tau, box_lower, box_upper)
                    assert np.abs(result.residual).sum() == pytest.approx(residual, abs=1e-9)
    assert optimal >= 24 and least >= 5


def test_beyond_max_facets_the_map_falls_back_to_the_lp(monkeypatch):
    from allocators import exact as module

    monkeypatch.setattr(module, "MAX_FACETS", 10)
    exact = module.ExactMap.build(ODIN_EFFECTIVENESS, [0.5, 1, 1, 1])
    assert not exact.explicit and MAX_FACETS == 20_000
    weights, demand, qpso, optimum = TABLES[0]
    np.testing.assert_allclose(exact.thrust(np.array(demand)), qpso, atol=5e-5)
    assert exact.optimum(demand) == pytest.approx(optimum, abs=1e-6)
    beyond = 3 * np.array(
        demand
    )  # t* = 3 * 62/75: Table 1's 0.826667 is 62/75 (the LP oracle agrees to 1e-15)
    thrust = exact.thrust_many(beyond[None])[0]
    np.testing.assert_allclose(
        ODIN_EFFECTIVENESS @ (np.array(weights) * thrust), beyond / (3 * 62 / 75), atol=1e-8
    )


def test_results_are_read_only():
    exact = ExactMap.build(HEAVY)
    zone = attainable(HEAVY)
    assert isinstance(zone, Attainable)
    for array in (exact.effectiveness, exact.lower, zone.facets.normals, zone.facets.offsets, zone.upper):
        with pytest.raises(ValueError, match="read-only"):
            array[0] = 1.0


@pytest.mark.parametrize("name", ["odin", "heavy", "generic-6x8"])
def test_thrust_many_over_several_blocks_equals_thrust_row_by_row(name):
    b = {**LAYOUTS, "generic-6x8": GENERIC_SIX_EIGHT}[name]
    rng = np.random.default_rng(13)
    upper = rng.uniform(0.5, 1.5, size=b.shape[1])
    exact = ExactMap.build(b, rng.uniform(0.3, 1.0, size=b.shape[1]), -0.8 * upper, upper)
    demands = rng.normal(size=(40_000, b.shape[0])) * 0.5
    batch = exact.thrust_many(demands)
    rows = rng.choice(demands.shape[0], size=4000, replace=False)
    expected = np.array([exact.thrust(tau) for tau in demands[rows]])
    np.testing.assert_allclose(batch[rows], expected, rtol=0, atol=1e-12)
    assert np.all(batch <= exact.upper) and np.all(batch >= exact.lower)
    assert exact.thrust_many(np.empty((0, b.shape[0]))).shape == (0, b.shape[1])


@pytest.mark.parametrize("name", sorted(LAYOUTS))
def test_map_is_positively_homogeneous_and_odd_under_symmetric_bounds(name):
    """t*(c tau) = c t*(tau) and T(c tau) = c T(tau) inside Z (c > 0); with [-1, 1], T(-tau) = -T(tau)."""
    b = LAYOUTS[name]
    rng = np.random.default_rng(17)
    exact = ExactMap.build(b)
    for tau in rng.normal(size=(300, b.shape[0])):
        tau = tau * 0.5 / exact.optimum(tau)
        scale = rng.uniform(0.1, 1.9)
        assert exact.optimum(scale * tau) == pytest.approx(scale * 0.5, rel=1e-12)
        np.testing.assert_allclose(exact.thrust(scale * tau), scale * exact.thrust(tau), atol=1e-12)
        np.testing.assert_allclose(exact.thrust(-tau), -exact.thrust(tau), atol=1e-12)


def test_direction_preserving_divides_each_row_by_its_own_utilisation_under_asymmetric_bounds():
    lower, upper = np.array([-0.5, -2.0]), np.array([1.0, 1.0])
    # hand: u([-1, 0.5]) = max(-1/1, -1/-0.5, 0.5/1, 0.5/-2) = 2, so it halves; u([0.5, -0.5]) = 0.5 < 1 stays
    rows = direction_preserving(np.array([[-1.0, 0.5], [0.5, -0.5]]), lower, upper)
    np.testing.assert_allclose(rows, [[-0.5, 0.25], [0.5, -0.5]], rtol=1e-15)
    np.testing.assert_allclose(direction_preserving(np.array([-1.0, 0.5]), lower, upper), [-0.5, 0.25])
    np.testing.assert_array_equal(direction_preserving(np.array([0.2, 0.1]), lower, upper), [0.2, 0.1])


def test_a_mixed_batch_on_a_layout_short_of_a_dof_is_judged_row_by_row_on_its_own_distance():
    weights, lower, upper = np.array([1.0, 1.0, 0.0, 0.0]), -np.ones(4), np.ones(4)
    a = ODIN_EFFECTIVENESS * weights
    inside = a @ np.array([0.3, -0.2, 0.0, 0.0])
    inside /= np.linalg.norm(inside)
    normal = np.linalg.svd(a)[0][:, 2]  # orthogonal to range(B W) = span(a_1, a_2)
    assert np.linalg.norm(normal @ a) < 1e-14
    batch = np.array([np.zeros(3), 0.01 * inside, 100.0 * inside, 0.01 * (inside + 1e-7 * normal)])
    # the last row is off the range by 1e-7 of its size (> RANGE_TOL = 1e-9): inf, whatever its neighbours
    expected = [0.0, utilisation_lp(a, batch[1], lower, upper), utilisation_lp(a, batch[2], lower, upper)]
    gauge = attainable(ODIN_EFFECTIVENESS, weights).gauge(batch)
    np.testing.assert_allclose(gauge[:3], expected, rtol=1e-9)
    assert gauge[3] == np.inf


def test_with_every_thruster_dead_the_gauge_is_zero_at_zero_and_infinite_elsewhere():
    zone = attainable(ODIN_EFFECTIVENESS, np.zeros(4))
    np.testing.assert_array_equal(zone.gauge(np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0]])), [0.0, np.inf])
    np.testing.assert_array_equal(zone.vertices(), np.zeros((1, 3)))


def test_one_live_thruster_spans_a_segment_from_its_lower_to_its_upper_bound():
    weights, column = np.array([1.0, 0.0, 0.0, 0.0]), ODIN_EFFECTIVENESS[:, 0]
    zone = attainable(ODIN_EFFECTIVENESS, weights, (-0.5, 1.0))
    np.testing.assert_allclose(
        sorted(zone.vertices().tolist()), sorted([(-0.5 * column).tolist(), column.tolist()])
    )
    assert zone.gauge(-0.25 * column) == pytest.approx(0.5, rel=1e-12)  # T_1 = -0.25 = 0.5 lower
    thrust, optimum = ExactMap.build(ODIN_EFFECTIVENESS, weights, -0.5, 1.0).solve(0.5 * column)
    np.testing.assert_allclose(thrust, [0.5, 0.0, 0.0, 0.0], atol=1e-12)
    assert optimum == pytest.approx(0.5, rel=1e-12)


def test_the_vertices_of_a_ten_thruster_layout_beyond_one_block_of_corners_are_scipys_hull():
    b = np.random.default_rng(5).normal(size=(3, 10))  # 1024 corners: two blocks of 512
    zone = attainable(b)
    vertices = zone.vertices()
    corners = np.array(list(itertools.product((-1.0, 1.0), repeat=10))) @ b.T
    hull = corners[ConvexHull(corners).vertices]
    assert len(vertices) == len(hull) == 2 * (1 + 9 + comb(9, 2))  # general position: 2 sum C(n-1, j<k)
    assert np.linalg.norm(hull[:, None] - vertices[None], axis=2).min(axis=1).max() < 1e-12
    assert zone.contains(vertices).all() and zone.contains(vertices[0]) is True


def test_a_demand_of_the_wrong_length_is_named_with_its_shape():
    with pytest.raises(LayoutError, match=r"demands must have shape \(3,\) or \(N, 3\), got \(2,\)"):
        attainable(ODIN_EFFECTIVENESS).gauge([0.1, 0.2])


def test_vertex_enumeration_beyond_its_corner_limit_is_refused_with_the_limit_named():
    zone = attainable(np.random.default_rng(6).normal(size=(3, 15)))  # 2^15 corners > MAX_CORNERS = 2^14
    with pytest.raises(LayoutError, match="vertex enumeration is limited to 16384 corners"):
        zone.vertices()


def test_beyond_max_facets_the_gauge_is_the_lps_on_asymmetric_bounds_and_a_lost_dof(monkeypatch):
    from allocators import exact as module

    monkeypatch.setattr(module, "MAX_FACETS", 2)
    lower, upper = np.array([-0.6, -1.1, -1.4, -0.9]), np.array([1.2, 0.7, 0.9, 1.1])
    rng = np.random.default_rng(8)
    for weights in (np.array([1.0, 0.6, 1.0, 0.8]), np.array([1.0, 1.0, 0.0, 0.0])):
        zone = module.attainable(ODIN_EFFECTIVENESS, weights, (lower, upper))
        assert zone.facets is None
        a = ODIN_EFFECTIVENESS * weights
        demands = rng.uniform(-1.0, 1.0, size=(4, 4)) @ a.T  # in range(B W) by construction
        expected = [utilisation_lp(a, tau, lower, upper) for tau in demands]
        np.testing.assert_allclose(zone.gauge(demands), expected, rtol=1e-9)
