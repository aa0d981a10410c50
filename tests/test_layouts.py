"""Example layouts beyond Odin (plant.layouts) and the 6-DOF thrust matrix they are built with."""

from __future__ import annotations

import numpy as np
import pytest

import allocators
from plant.layouts import LAYOUTS, attainable_demands, random_weights
from plant.thrusters import planar_thrust_matrix, spatial_thrust_matrix

NULL_SPACE = {"odin": 1, "planar-six": 3, "vectored-eight": 2}


def test_spatial_column_is_force_and_r_cross_f():
    b = spatial_thrust_matrix(np.array([[0.0, 1.0, 0.0]]), np.array([[1.0, 0.0, 0.0]]))
    np.testing.assert_array_equal(b[:, 0], [1, 0, 0, 0, 0, -1])


def test_spatial_matrix_of_a_planar_layout_has_the_planar_rows():
    rng = np.random.default_rng(0)
    xy, theta = rng.normal(size=(5, 2)), rng.uniform(-np.pi, np.pi, 5)
    spatial = spatial_thrust_matrix(np.c_[xy, np.zeros(5)], np.c_[np.cos(theta), np.sin(theta), np.zeros(5)])
    np.testing.assert_allclose(spatial[[0, 1, 5]], planar_thrust_matrix(xy, theta), atol=1e-15)
    np.testing.assert_allclose(spatial[2:5], 0.0, atol=1e-15)


@pytest.mark.parametrize("layout", list(LAYOUTS))
def test_layouts_are_normalised_full_rank_with_the_stated_null_space(layout):
    b = LAYOUTS[layout]()
    np.testing.assert_allclose(np.sum(np.abs(b), axis=1), 1.0)  # Eq. 11-12 normalisation
    k, m = b.shape
    assert np.linalg.matrix_rank(b) == k
    assert m - k == NULL_SPACE[layout]


def test_odin_layout_is_eq12():
    np.testing.assert_allclose(LAYOUTS["odin"](), allocators.ODIN_EFFECTIVENESS, rtol=0, atol=1e-15)


def test_random_weights_kill_at_most_max_dead_thrusters():
    weights = random_weights(6, 500, np.random.default_rng(1), max_dead=2)
    dead = np.sum(weights == 0.0, axis=1)
    assert set(dead) == {0, 1, 2}
    assert np.all(weights[weights > 0] >= 0.3) and np.all(weights <= 1.0)


@pytest.mark.parametrize("layout", list(LAYOUTS))
def test_attainable_demands_are_attainable(layout):
    b = LAYOUTS[layout]()
    rng = np.random.default_rng(2)
    weights = random_weights(b.shape[1], 200, rng, max_dead=1)
    batch = allocators.create("linf", b).allocate_many(attainable_demands(b, weights, rng), weights)
    assert batch.feasible.all()
