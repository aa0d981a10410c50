"""allocators.exact at its edges, each case against a hand solution or an independent oracle.

These pin behaviour that the mutation run of allocators/exact.py (.ci/mutation.py) found unpinned: the zero
and the uncontrollable demand, a demand whose largest entry is exactly 1, demands near the largest float on
a layout short of a DOF, and the single-demand and batch paths on the same inputs. Each test is small (well
under a second) so that the mutation run can afford it once per mutant.
"""

from __future__ import annotations

import numpy as np
import pytest

from allocators.exact import ExactMap
from allocators.odin import ODIN_EFFECTIVENESS
from tests.oracles import utilisation_lp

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
    rows, optima = exact.solve_many(np.zeros((2, 3)))
    np.testing.assert_array_equal(rows, np.zeros((2, 4)))
    np.testing.assert_array_equal(optima, [0.0, 0.0])


def test_an_uncontrollable_demand_on_a_layout_short_of_a_dof_gives_exact_zeros():
    """tau orthogonal to range(B W): nothing of it can be delivered, so T = 0 and t* = 0 exactly."""
    a = ODIN_EFFECTIVENESS * TWO_DEAD
    exact = ExactMap.build(ODIN_EFFECTIVENESS, TWO_DEAD)
    normal = _off_range_direction(a)
    thrust, optimum = exact.solve(0.3 * normal)
    np.testing.assert_array_equal(thrust, np.zeros(4))
    assert optimum == 0.0
    rows, optima = exact.solve_many(np.array([0.3 * normal, -2.0 * normal]))
    np.testing.assert_array_equal(rows, np.zeros((2, 4)))
    np.testing.assert_array_equal(optima, [0.0, 0.0])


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
