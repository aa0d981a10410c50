"""Odin's geometry (Eq. 10) normalised (Eq. 11) gives the printed B of Eq. 12."""

from __future__ import annotations

import numpy as np

import allocators
from plant.thrusters import (
    EQ10_PRINTED_YAW_SIGNS,
    ODIN_ARM,
    max_generalised_force,
    odin_effectiveness,
    odin_thrust_matrix,
    planar_thrust_matrix,
)


def test_normalised_geometry_equals_printed_eq12():
    np.testing.assert_allclose(odin_effectiveness(), allocators.ODIN_EFFECTIVENESS, atol=1e-15)


def test_eq10_force_rows_are_plus_minus_sin_45_and_yaw_row_is_plus_minus_arm():
    b = odin_thrust_matrix()
    np.testing.assert_allclose(np.abs(b[:2]), np.sin(np.pi / 4))
    np.testing.assert_allclose(np.abs(b[2]), ODIN_ARM)


def test_eq10_yaw_row_as_printed_would_leave_yaw_uncontrollable():
    printed = odin_thrust_matrix().copy()
    printed[2] = ODIN_ARM * EQ10_PRINTED_YAW_SIGNS
    assert np.linalg.matrix_rank(printed) == 2
    assert np.linalg.matrix_rank(odin_thrust_matrix()) == 3


def test_max_generalised_force_is_four_times_the_row_entry():
    np.testing.assert_allclose(
        max_generalised_force(odin_thrust_matrix(), 10.0), [40 * np.sin(np.pi / 4)] * 2 + [40 * ODIN_ARM]
    )


def test_planar_layout_yaw_moment_is_r_cross_f():
    b = planar_thrust_matrix(np.array([[1.0, 0.0], [0.0, 2.0]]), np.array([np.pi / 2, 0.0]))
    np.testing.assert_allclose(b, [[0, 1], [1, 0], [1, -2]], atol=1e-15)
