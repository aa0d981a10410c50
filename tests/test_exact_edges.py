"""allocators.exact at its edges, each case against a hand solution or an independent oracle.

These pin behaviour that the mutation run of allocators/exact.py (.ci/mutation.py) found unpinned: the zero
and the uncontrollable demand, a demand whose largest entry is exactly 1, demands near the largest float on
a layout short of a DOF, and the single-demand and batch paths on the same inputs. Each test is small (well
under a second) so that the mutation run can afford it once per mutant.
"""

from __future__ import annotations

import itertools
import warnings

import numpy as np
import pytest
from scipy.spatial import ConvexHull

from allocators import exact as module
from allocators.exact import MAX_CORNERS, ExactMap, LpResult, attainable
from allocators.odin import ODIN_EFFECTIVENESS
from tests.oracles import distinct_hyperplanes, least_l1_residual, utilisation_lp

#: Odin with thrusters 2 and 3 dead: B W has rank 2 (its range is span(a_0, a_1)).
TWO_DEAD = np.array([1.0, 1.0, 0.0, 0.0])


def _off_range_direction(a: np.ndarray) -> np.ndarray:
    """A unit vector orthogonal to range(a) (a of rank k - 1), by numpy's SVD of a alone."""
    normal = np.linalg.svd(a)[0][:, -1]
    assert np.linalg.norm(normal @ a) < 1e-14
    return normal


def test_a_zero_demand_gives_zero_thrust_and_zero_optimum_on_every_path():
    exact = ExactMap.build(ODIN_EFFECTIVENESS, [0.5, 1.0, 1.0, 1.0], -0.8, 1.0)
    thrust, optimum = exact.solve(np.zeros(3))
    np.testing.assert_array_equal(thrust, np.zeros(4))
    assert optimum == 0.0
    np.testing.assert_array_equal(exact.thrust(np.zeros(3)), np.zeros(4))
    with warnings.catch_warnings():  # and silently: no division by a zero t
        warnings.simplefilter("error")
        rows, optima = exact.solve_many(np.zeros((2, 3)))
    np.testing.assert_array_equal(rows, np.zeros((2, 4)))
    np.testing.assert_array_equal(optima, [0.0, 0.0])


def test_an_uncontrollable_demand_on_a_layout_short_of_a_dof_gives_exact_zeros():
    """tau orthogonal to range(B W): nothing of it can be delivered, so T = 0 and t* = 0 exactly. On Odin
    the normal is (1, 0, 1) / sqrt 2 and every product with it is exactly 0; a generic B leaves ~1e-16 of
    rounding in the facet scores, which must not become thrust."""
    b = np.random.default_rng(0).normal(size=(3, 4))
    a = b * TWO_DEAD
    exact = ExactMap.build(b, TWO_DEAD)
    normal = _off_range_direction(a)
    thrust, optimum = exact.solve(0.3 * normal)
    np.testing.assert_array_equal(thrust, np.zeros(4))
    assert optimum == 0.0
    rows, optima = exact.solve_many(np.array([0.3 * normal, -2.0 * normal]))
    np.testing.assert_array_equal(rows, np.zeros((2, 4)))
    np.testing.assert_array_equal(optima, [0.0, 0.0])
    reachable = a @ np.array([0.4, -0.3, 0.0, 0.0])  # beside a controllable row, each row is judged alone
    rows, optima = exact.solve_many(np.array([0.3 * normal, reachable]))
    np.testing.assert_array_equal(rows[0], np.zeros(4))
    assert optima[0] == 0.0
    np.testing.assert_allclose(rows[1], exact.solve(reachable)[0], rtol=0, atol=1e-15)


def test_a_demand_whose_largest_entry_is_one_is_allocated_like_any_other():
    """Hand solution: tau = (1, 0, 0) needs T = (-1, 1, 1, -1) (Eq. 12's X row sums |B_1i| to 1), t* = 1."""
    exact = ExactMap.build(ODIN_EFFECTIVENESS)
    thrust, optimum = exact.solve(np.array([1.0, 0.0, 0.0]))
    np.testing.assert_allclose(thrust, [-1.0, 1.0, 1.0, -1.0], atol=1e-12)
    assert optimum == pytest.approx(1.0, abs=1e-12)
    half, half_optimum = exact.solve(np.array([0.5, 0.0, 0.0]))
    np.testing.assert_allclose(half, [-0.5, 0.5, 0.5, -0.5], atol=1e-12)
    assert half_optimum == pytest.approx(0.5, abs=1e-12)


@pytest.mark.parametrize("size", [1e200, 1e300, 6e307])
def test_a_huge_controllable_demand_on_a_layout_short_of_a_dof_is_scaled_into_the_bounds(size):
    """A demand in range(B W) up to 6e307 (t* = 2.67 |tau| stays finite): direction preserved, T* / t*."""
    a = ODIN_EFFECTIVENESS * TWO_DEAD
    exact = ExactMap.build(ODIN_EFFECTIVENESS, TWO_DEAD, -0.8, 1.0)
    direction = a @ np.array([0.6, -0.3, 0.0, 0.0])
    direction /= np.abs(direction).max()
    t_unit = utilisation_lp(a, direction, np.full(4, -0.8), np.ones(4))
    thrust, optimum = exact.solve(size * direction)
    assert np.all(np.isfinite(thrust)) and np.all(thrust <= 1.0) and np.all(thrust >= -0.8)
    np.testing.assert_allclose(a @ thrust, direction / t_unit, rtol=0, atol=1e-9)
    assert optimum == pytest.approx(size * t_unit, rel=1e-9)
    rows, optima = exact.solve_many(np.array([size * direction]))
    np.testing.assert_allclose(rows[0], thrust, rtol=0, atol=1e-12)
    assert optima[0] == pytest.approx(size * t_unit, rel=1e-9)


def test_the_controllable_part_is_judged_against_range_tol_of_the_demands_own_size():
    """tau = n + eps r (n normal to range(B W), r in it, |tau| = 1, largest entry 1/sqrt 2): the part in
    the range counts as rounding noise up to RANGE_TOL = 1e-9 of |tau|, on solve and solve_many alike."""
    a = ODIN_EFFECTIVENESS * TWO_DEAD
    exact = ExactMap.build(ODIN_EFFECTIVENESS, TWO_DEAD)
    normal = _off_range_direction(a)
    inside = a @ np.array([1.0, 0.0, 0.0, 0.0])
    inside -= (inside @ normal) * normal
    inside /= np.linalg.norm(inside)
    below, above = normal + 0.8e-9 * inside, normal + 1.2e-9 * inside
    assert np.abs(below).max() == pytest.approx(2**-0.5, rel=1e-6)  # scaled by 1/0.707 inside solve
    np.testing.assert_array_equal(exact.solve(below)[0], np.zeros(4))
    np.testing.assert_array_equal(exact.solve_many(below[None])[0], np.zeros((1, 4)))
    thrust, optimum = exact.solve(above)
    np.testing.assert_allclose(a @ thrust, 1.2e-9 * inside, rtol=0, atol=1e-15)  # to rounding
    assert optimum > 0.0
    np.testing.assert_allclose(exact.solve_many(above[None])[0][0], thrust, rtol=1e-9, atol=0)
    # each row against its own size, not the batch's: beside 9 rows of size ~1, `above` is still delivered
    batch = np.vstack([above, np.tile(a @ np.array([0.4, -0.3, 0.0, 0.0]), (9, 1))])
    np.testing.assert_allclose(exact.solve_many(batch)[0][0], thrust, rtol=1e-9, atol=0)


def test_a_batch_gauge_is_a_float_array_even_with_every_thruster_dead():
    gauge = attainable(ODIN_EFFECTIVENESS, np.zeros(4)).gauge(np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0]]))
    assert gauge.dtype == np.float64
    np.testing.assert_array_equal(gauge, [0.0, np.inf])


def test_a_demand_exactly_on_the_boundary_is_contained_with_zero_tolerance():
    """B = [1 1], bounds [-1, 1]: Z = [-2, 2], and the gauge of 2 is exactly 1 (g = 1/2, a power of two)."""
    zone = attainable(np.array([[1.0, 1.0]]))
    assert zone.gauge([2.0]) == 1.0
    assert zone.contains([2.0], tol=0.0) is True
    assert zone.contains([-2.0], tol=0.0) is True
    assert zone.contains([2.0 + 1e-12], tol=0.0) is False


def test_vertex_enumeration_admits_exactly_max_corners_and_matches_scipys_hull():
    """14 live thrusters in 2-D: 2^14 = MAX_CORNERS corners, enumerated; the vertices are scipy's hull."""
    b = np.random.default_rng(12).normal(size=(2, 14))
    assert MAX_CORNERS == 2**14
    vertices = attainable(b).vertices()
    corners = np.array(list(itertools.product((-1.0, 1.0), repeat=14))) @ b.T
    hull = corners[ConvexHull(corners).vertices]
    assert len(vertices) == len(hull) == 28  # a zonogon of 14 generators in general position: 2 n vertices
    assert np.linalg.norm(hull[:, None] - vertices[None], axis=2).min(axis=1).max() < 1e-12


def test_every_block_of_512_corners_is_judged_including_the_corner_just_past_the_first_block():
    """Column 0 points to +x, the other nine to -x: the corner (upper, lower, ..., lower), which is the
    513th of itertools.product's order (index 512), maximises x and so is a vertex (scipy's hull agrees)."""
    b = np.random.default_rng(5).normal(size=(3, 10))
    b[0, 0], b[0, 1:] = abs(b[0, 0]), -np.abs(b[0, 1:])
    vertices = attainable(b).vertices()
    corners = np.array(list(itertools.product((-1.0, 1.0), repeat=10))) @ b.T
    assert np.linalg.norm(vertices - corners[512], axis=1).min() < 1e-12
    hull = corners[ConvexHull(corners).vertices]
    assert len(vertices) == len(hull)
    assert np.linalg.norm(hull[:, None] - vertices[None], axis=2).min(axis=1).max() < 1e-12


@pytest.mark.parametrize("factor", [1e-9, 1e9])
def test_the_vertices_scale_with_the_effectiveness(factor):
    """Z(c B) = c Z(B): the 14 vertices of Odin's zonotope, times c (every tolerance is relative)."""
    reference = attainable(ODIN_EFFECTIVENESS).vertices()
    scaled = attainable(factor * ODIN_EFFECTIVENESS).vertices() / factor
    assert scaled.shape == reference.shape == (14, 3)
    assert np.linalg.norm(scaled[:, None] - reference[None], axis=2).min(axis=1).max() < 1e-12


def test_a_failed_lp_fallback_raises_naming_the_lps_status(monkeypatch):
    def failing(a, tau, lower, upper, box_lower=None, box_upper=None):
        return LpResult(np.zeros(a.shape[1]), float("nan"), -tau, "failed: HiGHS gave up", False)

    monkeypatch.setattr(module, "MAX_FACETS", 10)
    monkeypatch.setattr(module, "linf_lp", failing)
    exact = module.ExactMap.build(ODIN_EFFECTIVENESS)
    assert not exact.explicit and exact.facet_count == 0
    with pytest.raises(RuntimeError, match=r"^the LP fallback failed: failed: HiGHS gave up$"):
        exact.solve(np.array([0.1, 0.2, 0.3]))


def test_each_facet_marks_the_thrusters_in_its_plane_and_never_a_dead_one():
    """Odin's 4 columns in general position in 3-D: each plane holds exactly 2 of them (hand count) and each
    of the C(4, 2) = 6 pairs spans one plane, i.e. two facets (+h, -h). With thruster 3 dead, the 3 live
    columns span C(3, 2) = 3 planes of 2 live columns each, and the dead one is in none."""
    facets = attainable(ODIN_EFFECTIVENESS).facets
    assert facets.in_plane.dtype == bool and facets.in_plane.shape == (12, 4)
    assert np.all(facets.in_plane.sum(axis=1) == 2)
    pairs = sorted(tuple(np.flatnonzero(row)) for row in facets.in_plane)
    assert pairs == sorted(2 * list(itertools.combinations(range(4), 2)))
    for normal, row in zip(facets.normals, facets.in_plane, strict=True):  # numpy: h . b_i = 0 in the plane
        np.testing.assert_allclose(normal @ ODIN_EFFECTIVENESS[:, row], 0.0, atol=1e-12)
    # unit normals h, and offsets d(h) = sum_i max(h.b_i upper_i, h.b_i lower_i) (here |h.b_i| summed)
    np.testing.assert_allclose(np.linalg.norm(facets.normals, axis=1), 1.0, rtol=1e-12)
    np.testing.assert_allclose(
        facets.offsets, np.abs(facets.normals @ ODIN_EFFECTIVENESS).sum(axis=1), rtol=1e-12
    )
    weights = np.array([1.0, 0.5, 1.0, 0.0])
    zone = attainable(ODIN_EFFECTIVENESS, weights)
    np.testing.assert_array_equal(zone.weights, weights)
    assert not zone.facets.in_plane[:, 3].any()
    assert np.all(zone.facets.in_plane.sum(axis=1) == 2)


def test_a_batch_with_every_one_of_65_thrusters_dead_is_zero_on_the_grouped_path():
    """More than FLAT_LIMIT = 64 thruster entries: the batch goes through the grouped path, with one map."""
    exact = ExactMap.build(np.random.default_rng(1).normal(size=(2, 65)), np.zeros(65))
    assert exact.facet_count == 0  # no live thruster, no facet
    thrust, optimum = exact.solve_many(np.array([[0.3, -0.2], [0.0, 0.0], [5.0, 1.0]]))
    np.testing.assert_array_equal(thrust, np.zeros((3, 65)))
    np.testing.assert_array_equal(optimum, np.zeros(3))


def test_a_layout_of_64_thrusters_beyond_the_62_bit_plane_codes_has_the_brute_force_planes_and_lp_gauge():
    """k = 2: each column spans its own line, except the repeated ones (columns 60-63 repeat 0-3, scaled)."""
    b = np.random.default_rng(21).normal(size=(2, 64))
    b[:, 60:] = b[:, :4] * np.array([2.0, -1.0, 0.5, 3.0])
    exact = ExactMap.build(b)
    assert exact.facet_count == 2 * distinct_hyperplanes(b) == 2 * 60
    zone = attainable(b)
    assert sorted(zone.facets.in_plane.sum(axis=1)) == [1] * 112 + [2] * 8  # 4 lines hold a repeated pair
    demands = np.random.default_rng(22).normal(size=(6, 2)) * 10.0
    ones = np.ones(64)
    expected = [utilisation_lp(b, tau, -ones, ones) for tau in demands]
    np.testing.assert_allclose(zone.gauge(demands), expected, rtol=1e-9)
    np.testing.assert_allclose(exact.solve_many(demands)[1], expected, rtol=1e-9)


def test_a_short_column_is_judged_in_a_plane_by_its_own_direction_not_by_the_layouts_scale():
    """The planes a layout's columns span do not change when a column is scaled, so the brute-force count
    on unit columns is the oracle. Column 4 is 1e-4 long and leaves the plane of columns 1 and 2 by
    1e-6 rad: against its own length (PLANE_TOL |a_4|) it is off that plane, so there are C(4, 2) = 6
    planes of two columns each (no three columns lie within 1e-6 rad of one plane); against the layout's
    scale (PLANE_TOL max |a|) it would be counted in the plane of columns 1 and 2, a degenerate facet."""
    direction = np.array([1.0, 1.0, np.sqrt(2.0) * 1e-6])
    b = np.column_stack([np.eye(3), 1e-4 * direction / np.linalg.norm(direction)])
    unit = b / np.linalg.norm(b, axis=0)
    exact = ExactMap.build(b)
    assert exact.facet_count == 2 * distinct_hyperplanes(unit) == 2 * 6
    np.testing.assert_array_equal(module.spanned_planes(b)[1].sum(axis=1), [2] * 6)
    np.testing.assert_array_equal(attainable(b).facets.in_plane.sum(axis=1), [2] * 12)
    demands = np.random.default_rng(23).normal(size=(6, 3))
    ones = np.ones(4)
    expected = [utilisation_lp(b, tau, -ones, ones) for tau in demands]
    np.testing.assert_allclose(exact.solve_many(demands)[1], expected, rtol=1e-9)


def test_more_planes_than_the_limit_are_refused_and_as_many_are_not():
    """Odin's 4 columns span 6 distinct planes (k = 3): a limit of 5 stops the enumeration, 6 does not."""
    with pytest.raises(module._TooManyFacets):
        module.spanned_planes(ODIN_EFFECTIVENESS, limit=5)
    normals, masks, bases = module.spanned_planes(ODIN_EFFECTIVENESS, limit=6)
    assert normals.shape == (6, 3) and masks.shape == (6, 4) and bases.shape == (6, 3, 2)


def test_demands_of_nearly_the_largest_float_keep_their_direction_on_the_batch_path():
    """tau = 1.7e308 (1, 1, 0) on Odin: t* = 1.7e308 t*(1, 1, 0) overflows to inf (silently, as on the
    single path), the thrust must not: it is the direction-preserving T* / t* of (1, 1, 0), as solve gives."""
    exact = ExactMap.build(ODIN_EFFECTIVENESS)
    direction = np.array([1.0, 1.0, 0.0])
    t_unit = utilisation_lp(ODIN_EFFECTIVENESS, direction, -np.ones(4), np.ones(4))
    assert t_unit > 1.06  # so 1.7e308 t_unit is beyond the largest float
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        rows, optima = exact.solve_many(np.array([1.7e308 * direction, direction]))
    assert optima[0] == np.inf and optima[1] == pytest.approx(t_unit, rel=1e-12)
    expected = exact.solve(direction)[0]
    np.testing.assert_allclose(ODIN_EFFECTIVENESS @ expected, direction / t_unit, rtol=0, atol=1e-12)
    np.testing.assert_allclose(rows, [expected, expected], rtol=0, atol=1e-12)
    np.testing.assert_allclose(exact.solve(1.7e308 * direction)[0], expected, rtol=0, atol=1e-12)


def _failing_highs(statuses):
    """A stand-in for scipy.optimize.linprog answering the given statuses in turn (2: infeasible)."""
    from scipy.optimize import OptimizeResult

    answers = iter(statuses)

    def linprog(*args, **kwargs):
        status = next(answers)
        return OptimizeResult(status=status, message=f"HiGHS status {status}", x=None, fun=None)

    return linprog


@pytest.mark.parametrize(("statuses", "message"), [((4,), "HiGHS status 4"), ((2, 1), "HiGHS status 1")])
def test_a_failed_highs_answer_gives_zero_thrust_nan_utilisation_and_the_message(
    monkeypatch, statuses, message
):
    """The utilisation LP failing (4: numerical difficulties), or the least-residual LP after an infeasible
    one (2, then 1: iteration limit): no thrust is found, and the result says so."""
    import scipy.optimize

    monkeypatch.setattr(scipy.optimize, "linprog", _failing_highs(statuses))
    tau = np.array([0.1, -0.2, 0.3])
    result = module.linf_lp(ODIN_EFFECTIVENESS, tau, -1.0, 1.0)
    assert result.ok is False
    assert result.status == f"failed: {message}"
    np.testing.assert_array_equal(result.thrust, np.zeros(4))
    assert np.isnan(result.t)
    np.testing.assert_array_equal(result.residual, -tau)


def test_a_least_residual_answer_reports_the_utilisation_of_its_thrust():
    """A box around (0.5, 0.5, 0.5, 0.5) cannot give tau = (1, 0, 0): HiGHS's least-residual thrust has
    its own u(T) = max_i |T_i| (bounds [-1, 1]) as t."""
    tau = np.array([1.0, 0.0, 0.0])
    result = module.linf_lp(ODIN_EFFECTIVENESS, tau, -1.0, 1.0, np.full(4, 0.4), np.full(4, 0.6))
    assert result.status == "least-residual" and result.ok
    assert result.t == pytest.approx(np.abs(result.thrust).max(), rel=1e-12)
    np.testing.assert_allclose(result.residual, ODIN_EFFECTIVENESS @ result.thrust - tau, atol=1e-15)


def test_a_crossed_box_is_refused_naming_only_the_crossed_thrusters_and_an_equal_one_is_fixed():
    """box_lower = box_upper pins a thruster (allowed); box_lower > box_upper is refused, naming it."""
    low, high = np.array([-1.0, 0.2, 0.5, -1.0]), np.array([1.0, 0.2, 0.4, 1.0])
    with pytest.raises(module.BoundsError, match=r"^box_lower > box_upper at thrusters \[2\]$"):
        module.linf_lp(ODIN_EFFECTIVENESS, np.array([0.1, 0.0, 0.0]), -1.0, 1.0, low, high)
    high[2] = 0.6
    tau = ODIN_EFFECTIVENESS @ np.array([0.1, 0.2, 0.55, -0.3])
    result = module.linf_lp(ODIN_EFFECTIVENESS, tau, -1.0, 1.0, low, high)
    assert result.status == "optimal"
    assert result.thrust[1] == pytest.approx(0.2, abs=1e-12)
    np.testing.assert_allclose(result.residual, 0.0, atol=1e-12)


def test_the_lps_keep_their_accuracy_for_demands_of_size_1e_8_and_1e_6():
    """HiGHS runs with 1e-10 feasibility tolerances: at its 1e-7 defaults a demand of 1e-8 is met by half
    the thrust. t* of Table 1's demand is 62/75 (tests/test_exact.py), homogeneous in the demand."""
    tau = 1e-8 * np.array([0.41, 0.35, 0.27])
    weights = np.array([0.5, 1.0, 1.0, 1.0])
    result = module.linf_lp(ODIN_EFFECTIVENESS * weights, tau, -1.0, 1.0)
    assert result.t == pytest.approx(1e-8 * 62 / 75, rel=1e-9)
    np.testing.assert_allclose(result.residual, 0.0, atol=1e-18)
    # and the least-residual LP: a box [0.4, 0.6] 1e-6 cannot give 1e-6 (1, 0, 0); its least |A T - tau|_1
    # by the oracle (at HiGHS's defaults it is 17 % larger)
    tau, low, high = 1e-6 * np.array([1.0, 0.0, 0.0]), np.full(4, 0.4e-6), np.full(4, 0.6e-6)
    result = module.linf_lp(ODIN_EFFECTIVENESS, tau, -1.0, 1.0, low, high)
    assert result.status == "least-residual"
    assert np.abs(result.residual).sum() == pytest.approx(
        least_l1_residual(ODIN_EFFECTIVENESS, tau, low, high), rel=1e-6
    )


def test_the_optimum_is_a_float_for_one_demand_and_an_array_for_rows_on_both_paths(monkeypatch):
    """Explicit map and LP fallback (MAX_FACETS patched): t* per row equals t* row by row (the LP oracle)."""
    rows = np.array([[0.41, 0.35, 0.27], [-0.2, 0.1, 0.05], [0.0, 0.0, 0.3]])
    ones = np.ones(4)
    expected = [utilisation_lp(ODIN_EFFECTIVENESS, tau, -ones, ones) for tau in rows]
    for explicit in (True, False):
        if not explicit:
            monkeypatch.setattr(module, "MAX_FACETS", 10)
        exact = module.ExactMap.build(ODIN_EFFECTIVENESS)
        assert exact.explicit is explicit
        single = exact.optimum(rows[0])
        assert isinstance(single, float) and single == pytest.approx(expected[0], rel=1e-9)
        batch = exact.optimum(rows)
        assert isinstance(batch, np.ndarray) and batch.shape == (3,)
        np.testing.assert_allclose(batch, expected, rtol=1e-9)


@pytest.mark.parametrize(("limit", "explicit"), [(8, True), (7, False)])
def test_the_leaves_of_nested_maps_count_against_max_facets(monkeypatch, limit, explicit):
    """k = 2 with a_3 = a_0: 3 lines (a_0 and a_3 share one), 6 facets; the 2 on a_0's line are degenerate,
    each with a 1-D sub-level of 2 facets, so 4 + 2 x 2 = 8 leaves (hand count). MAX_FACETS = 8 builds the
    map, 7 falls back to the LP; both give the LP oracle's t* and meet the demand."""
    b = np.array([[1.0, 0.0, 0.6, 1.0], [0.0, 1.0, 0.8, 0.0]])
    monkeypatch.setattr(module, "MAX_FACETS", limit)
    exact = module.ExactMap.build(b)
    assert exact.explicit is explicit
    tau = np.array([0.9, 0.2])
    thrust, optimum = exact.solve(tau)
    assert optimum == pytest.approx(utilisation_lp(b, tau, -np.ones(4), np.ones(4)), rel=1e-9)
    np.testing.assert_allclose(b @ thrust, tau, atol=1e-12)


def test_a_batch_on_a_small_layout_with_a_degenerate_facet_descends_its_nested_map():
    """The 2-D layout above (a_3 = a_0, 6 maps x 4 thrusters, few enough for the flat path if none were
    degenerate): demands along a_0's line need the nested map, which splits a_0's share with a_3."""
    b = np.array([[1.0, 0.0, 0.6, 1.0], [0.0, 1.0, 0.8, 0.0]])
    exact = ExactMap.build(b)
    demands = np.array([[0.1, 1.6], [-0.2, -1.5], [0.9, 0.2], [0.3, -0.9]])
    rows, optima = exact.solve_many(demands)
    for tau, row, optimum in zip(demands, rows, optima, strict=True):
        thrust = exact.solve(tau)[0]
        np.testing.assert_allclose(row, thrust, rtol=0, atol=1e-12)
        np.testing.assert_allclose(b @ row, tau, atol=1e-12)
        assert optimum == pytest.approx(utilisation_lp(b, tau, -np.ones(4), np.ones(4)), rel=1e-9)
    # y-dominant demands lie on a_0's line's facet: a_1, a_2 at their bound, a_0 = a_3 split the rest of x
    for row in rows[:2]:
        assert abs(row[1]) == pytest.approx(abs(row[2]), abs=1e-12) and abs(row[0]) > 0.01
        assert row[0] == pytest.approx(row[3], abs=1e-12)


def test_a_built_map_keeps_its_weights_and_says_whether_a_dof_is_lost():
    weights = np.array([0.5, 1.0, 1.0, 0.8])
    exact = ExactMap.build(ODIN_EFFECTIVENESS, weights)
    np.testing.assert_array_equal(exact.weights, weights)
    assert exact.rank_deficient is False and exact.explicit is True
    dead = ExactMap.build(ODIN_EFFECTIVENESS, np.zeros(4))  # rank 0: the zero map, still explicit
    assert dead.rank_deficient is True and dead.explicit is True
    assert dead.optimum(np.array([0.1, 0.2, 0.3])) == 0.0


def test_a_tiny_controllable_demand_on_a_layout_short_of_a_dof_is_delivered():
    """1e-200 times a demand in range(B W): the thrust is 1e-200 times the unit demand's (homogeneity),
    not the zero of an uncontrollable demand (its square would underflow to 0)."""
    exact = ExactMap.build(ODIN_EFFECTIVENESS, TWO_DEAD)
    direction = (ODIN_EFFECTIVENESS * TWO_DEAD) @ np.array([0.6, -0.3, 0.0, 0.0])
    unit, unit_optimum = exact.solve(direction)
    thrust, optimum = exact.solve(1e-200 * direction)
    assert np.abs(unit).max() > 0.1
    np.testing.assert_allclose(thrust, 1e-200 * unit, rtol=1e-12, atol=0)
    assert optimum == pytest.approx(1e-200 * unit_optimum, rel=1e-12)


def test_all_planes_of_60_thrusters_are_kept_where_plane_codes_exceed_a_floats_53_bits():
    """60 generic columns in 3-D: each of the C(60, 2) = 1770 pairs spans its own plane (hand count), and
    pairs sharing a high-numbered column differ in low bits that a float code would round away."""
    b = np.random.default_rng(31).normal(size=(3, 60))
    normals, masks, bases = module.spanned_planes(b)
    assert normals.shape == (1770, 3) and bases.shape == (1770, 3, 2)
    assert np.all(masks.sum(axis=1) == 2)
    assert len({tuple(np.flatnonzero(mask)) for mask in masks}) == 1770


@pytest.mark.parametrize(
    ("name", "limit", "explicit"),
    [
        ("MAX_SUBSETS", 6, True),
        ("MAX_SUBSETS", 5, False),
        ("MAX_FACETS", 12, True),
        ("MAX_FACETS", 11, False),
    ],
)
def test_the_map_is_built_up_to_exactly_its_subset_and_facet_limits(monkeypatch, name, limit, explicit):
    """Odin: C(4, 2) = 6 column pairs span 6 planes, 12 facets, 12 leaves (hand count). At the limit the
    map is built; one below, the LP answers (the same t*, by the oracle)."""
    monkeypatch.setattr(module, name, limit)
    exact = module.ExactMap.build(ODIN_EFFECTIVENESS)
    assert exact.explicit is explicit
    tau = np.array([0.41, 0.35, 0.27])
    assert exact.optimum(tau) == pytest.approx(
        utilisation_lp(ODIN_EFFECTIVENESS, tau, -np.ones(4), np.ones(4))
    )


@pytest.mark.parametrize(
    ("effectiveness", "weights", "message"),
    [
        ([["a", "b"], ["c", "d"]], None, "effectiveness is not a numeric matrix: "),
        (np.full((3, 4), np.inf), None, "effectiveness has non-finite entries"),
        (ODIN_EFFECTIVENESS, ["x", 1, 1, 1], "weights are not numeric: "),
        (ODIN_EFFECTIVENESS, [1.0, np.nan, 1.0, 1.0], "weights have non-finite entries"),
    ],
)
def test_each_bad_layout_input_is_refused_with_its_own_whole_message(effectiveness, weights, message):
    pattern = "^" + message.replace("(", r"\(") + ("" if message.endswith(": ") else "$")
    with pytest.raises(module.LayoutError, match=pattern):
        ExactMap.build(effectiveness, weights)
    with pytest.raises(module.LayoutError, match=pattern):
        attainable(effectiveness, weights)


def test_integer_effectiveness_and_weights_are_stored_as_floats():
    exact = ExactMap.build(np.array([[1, 0, 1], [0, 1, 1]]), [1, 1, 0])
    assert exact.effectiveness.dtype == np.float64 and exact.weights.dtype == np.float64
    zone = attainable(np.array([[1, 0, 1], [0, 1, 1]]), [1, 1, 0])
    assert zone.effectiveness.dtype == np.float64 and zone.weights.dtype == np.float64
