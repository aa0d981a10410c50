"""Pseudo-inverse family (Eqs. 13, 16, 17) and the T- / S-approximations."""

from __future__ import annotations

import numpy as np
import pytest

import allocators
from allocators import Outcome
from allocators.pseudo_inverse import saturate

B = allocators.ODIN_EFFECTIVENESS


def test_inverse_eq13_equals_wpinv_for_one_dead_thruster():
    rng = np.random.default_rng(0)
    inverse, wpinv = allocators.create("inverse"), allocators.create("wpinv")
    for dead in range(4):
        w = np.ones(4)
        w[dead] = 0.0
        for tau in rng.uniform(-0.4, 0.4, size=(20, 3)):
            np.testing.assert_allclose(
                inverse.allocate(tau, w).thrust, wpinv.allocate(tau, w).thrust, atol=1e-12
            )


def test_inverse_solves_the_square_system_of_the_live_thrusters():
    tau = np.array([0.1, 0.05, -0.1])
    result = allocators.create("inverse").allocate(tau, [1, 0, 1, 1])
    assert result.thrust[1] == 0.0 and result.feasible
    np.testing.assert_allclose(np.delete(B, 1, axis=1) @ np.delete(result.thrust, 1), tau, atol=1e-14)


def test_pinv_ignores_the_weights_like_a_controller_without_accommodation():
    pinv = allocators.create("pinv")
    tau = np.array([0.1, 0.2, 0.05])
    np.testing.assert_array_equal(pinv.allocate(tau, [0, 1, 1, 1]).thrust, pinv.allocate(tau).thrust)
    assert not pinv.allocate(tau, [0, 1, 1, 1]).feasible


def test_wpinv_meets_eq16_inside_the_bounds():
    result = allocators.create("wpinv").allocate([0.1, 0.05, 0.02], [1, 0.75, 0.5, 1])
    assert result.outcome == Outcome.UNSATURATED and result.feasible
    assert not result.rank_deficient and result.fallback is None and result.stage is None


def test_truncation_clips_and_scaling_keeps_direction():
    raw = np.array([0.5, -2.0, 1.5, 0.1])
    lower, upper = -np.ones(4), np.ones(4)
    truncated, outcome = saturate(raw, "truncate", lower, upper)
    np.testing.assert_array_equal(truncated, [0.5, -1.0, 1.0, 0.1])
    assert outcome == Outcome.TRUNCATED
    scaled, outcome = saturate(raw, "scale", lower, upper)
    np.testing.assert_allclose(scaled, raw / 2.0)
    assert outcome == Outcome.SCALED
    for saturation in ("truncate", "scale"):
        inside, outcome = saturate(raw / 4, saturation, lower, upper)
        np.testing.assert_array_equal(inside, raw / 4)
        assert outcome == Outcome.UNSATURATED


@pytest.mark.parametrize("name", ["pinv", "wpinv", "wpinv-eq17", "truncate", "scale", "inverse"])
def test_batch_equals_single_calls(name):
    rng = np.random.default_rng(1)
    allocator = allocators.create(name)
    demands = rng.uniform(-0.6, 0.6, size=(50, 3))
    weights = rng.choice([0.0, 0.5, 1.0], size=(50, 4))
    batch = allocator.allocate_many(demands, weights)
    for i in range(50):
        single = allocator.allocate(demands[i], weights[i])
        np.testing.assert_allclose(batch.thrust[i], single.thrust, atol=1e-12)
        assert batch[i].outcome == single.outcome and batch.outcome[i] == single.outcome
        assert batch.rank_deficient[i] == single.rank_deficient
        assert batch.fallback[i] == single.fallback and batch.stage[i] == single.stage


def test_eq17_leaves_dead_thrusters_out():
    result = allocators.create("wpinv-eq17").allocate([0.1, 0.1, 0.0], [0, 1, 1, 1])
    assert result.thrust[0] == 0.0


@pytest.mark.parametrize("name", ["wpinv", "wpinv-eq17", "inverse", "scale"])
def test_losing_a_dof_to_faults_is_reported_as_rank_deficient(name):
    allocator = allocators.create(name)
    result = allocator.allocate([0.2, 0.1, 0.3], [0, 0, 1, 1])
    assert result.rank_deficient and not result.feasible
    batch = allocator.allocate_many(
        np.array([[0.2, 0.1, 0.3], [0.1, 0.0, 0.0]]), np.array([[0, 0, 1, 1], [1, 1, 1, 1]])
    )
    assert batch.rank_deficient[0] and not batch.rank_deficient[1]


def test_pinv_cannot_know_about_rank_loss_it_ignores_the_weights():
    assert not allocators.create("pinv").allocate([0.2, 0.1, 0.3], [0, 0, 1, 1]).rank_deficient


# -- pinned by the mutation run (.ci/mutation.py allocators/pseudo_inverse.py) ---------------------------

#: A layout with a singular value ~1e-12 of the largest: its third row is the first plus 1e-12 of another.
NEAR = np.array([[1.0, 0.0, 0.5, 0.5], [0.0, 1.0, 0.5, -0.5], [1.0, 1e-12, 0.5, 0.5 + 1e-12]])


@pytest.mark.parametrize("base", ["pinv", "wpinv", "eq17", "inverse"])
def test_a_singular_value_below_the_rank_tolerance_counts_as_zero_in_every_map(base):
    """RANK_TOL (1e-10), not numpy's default (~1e-15): the 1e-12 direction is dropped, so the map stays
    of order 1 instead of 1e12."""
    from allocators.pseudo_inverse import thrust_map

    assert np.abs(thrust_map(NEAR, np.ones(4), base)).max() < 10.0


NEARLY = np.array([[1.0, 0.0, 0.5, 0.5], [0.0, 1.0, 0.5, -0.5], [1.0, 1e-7, 0.5, 0.5 + 1e-7]])


@pytest.mark.parametrize("base", ["pinv", "wpinv", "eq17"])
def test_a_direction_of_b_above_the_rank_tolerance_is_reached_by_every_map_eq17_included(base):
    """B's smallest singular value here is about 1e-7 of its largest, above RANK_TOL (1e-10): every map
    keeps that direction, so B P = I. Eq. 17's Gramian B W^-1 B^T squares it to about 1e-14, below
    RANK_TOL: a map that judged rank there would drop the direction (B P != I)."""
    from allocators.pseudo_inverse import thrust_map

    singular = np.linalg.svd(NEARLY, compute_uv=False)
    assert 1e-9 < singular[-1] / singular[0] < 1e-6
    np.testing.assert_allclose(NEARLY @ thrust_map(NEARLY, np.ones(4), base), np.eye(3), atol=1e-6)


def test_eq17_is_the_weighted_least_norm_map_of_the_printed_formula():
    """Oracle: Eq. 17 as printed, W^-1 B^T (B W^-1 B^T)^-1 with np.linalg.inv, on Odin (well conditioned)."""
    from allocators.pseudo_inverse import thrust_map

    weights = np.array([0.5, 1.0, 0.25, 0.8])
    w_inv = np.diag(1.0 / weights)
    printed = w_inv @ B.T @ np.linalg.inv(B @ w_inv @ B.T)
    np.testing.assert_allclose(thrust_map(B, weights, "eq17"), printed, atol=1e-12)


@pytest.mark.parametrize("base", ["pinv", "wpinv", "eq17", "inverse"])
def test_maps_of_stacked_and_integer_weights_are_the_maps_of_each_row(base):
    from allocators.pseudo_inverse import thrust_map

    weights = np.array(
        [[[1, 1, 0, 1], [1, 1, 1, 1], [1, 0, 1, 1]], [[0, 1, 1, 1], [1, 1, 1, 0], [1, 1, 1, 1]]]
    )
    stacked = thrust_map(B, weights, base)
    assert stacked.shape == (2, 3, 4, 3)
    for index in np.ndindex(2, 3):
        np.testing.assert_allclose(
            stacked[index], thrust_map(B, weights[index].astype(float), base), atol=1e-14
        )


def test_eq13_inverts_the_square_live_block_exactly_with_its_weights():
    """Eq. 13: the live columns of B W, weights applied (not divided), inverted as a square matrix."""
    from allocators.pseudo_inverse import inverse_map

    weights = np.array([0.0, 0.5, 1.0, 0.75])
    np.testing.assert_array_equal(inverse_map(B, weights)[1:], np.linalg.inv(B[:, 1:] * weights[1:]))
    assert not inverse_map(B, weights)[0].any()


def test_unknown_bases_and_saturations_are_refused_with_the_whole_message():
    from allocators.errors import OptionError
    from allocators.pseudo_inverse import PseudoInverse, thrust_map

    bases = r"unknown pseudo-inverse base 'lsq'; choose one of pinv, wpinv, eq17, inverse$"
    with pytest.raises(OptionError, match=f"^{bases}"):
        PseudoInverse(base="lsq")
    with pytest.raises(OptionError, match=f"^{bases}"):
        thrust_map(B, np.ones(4), "lsq")
    with pytest.raises(OptionError, match=r"^unknown saturation 'clip'; choose one of truncate, scale$"):
        PseudoInverse(saturation="clip")


@pytest.mark.parametrize(
    ("base", "saturation", "name"),
    [
        ("pinv", "truncate", "pinv"),
        ("wpinv", "truncate", "wpinv"),
        ("eq17", "truncate", "wpinv-eq17"),
        ("inverse", "truncate", "inverse"),
        ("wpinv", "scale", "scale"),
        ("pinv", "scale", "scale(base=pinv)"),
    ],
)
def test_a_directly_built_allocator_names_its_options(base, saturation, name):
    from allocators.pseudo_inverse import PseudoInverse

    assert PseudoInverse(base=base, saturation=saturation).method == name


def test_the_constructor_keeps_its_matrix_bounds_and_tolerance():
    from allocators.pseudo_inverse import PseudoInverse

    b = np.array([[1.0, 0.0, 1.0], [0.0, 1.0, 1.0]])
    allocator = PseudoInverse(b, bounds=(-0.5, 0.8), tolerance=1e-3)
    np.testing.assert_array_equal(allocator.effectiveness, b)
    assert allocator.lower.tolist() == [-0.5] * 3 and allocator.upper.tolist() == [0.8] * 3
    assert allocator.tolerance == 1e-3


@pytest.mark.parametrize("path", ["solve", "solve_many"])
def test_a_raw_thrust_within_the_round_off_tolerance_of_a_bound_is_unsaturated_and_put_on_it(path):
    """B = I makes the raw thrust the demand: 1 + 1e-12 and -(1 + 1e-12) are exactly upper + ROUND_OFF and
    lower - ROUND_OFF (inside), 1 - 1e-12 is inside, 1 + 3e-12 is not."""
    from allocators.pseudo_inverse import ROUND_OFF

    plan = allocators.create("wpinv", np.eye(3)).prepare()
    edge = np.array([1.0 + ROUND_OFF, -(1.0 + ROUND_OFF), 1.0 - ROUND_OFF])
    beyond = np.array([1.0 + 3 * ROUND_OFF, 0.5, 0.0])

    def one(demand):
        return plan.solve(demand) if path == "solve" else plan.solve_many(demand[None])[0]

    inside = one(edge)
    assert inside.outcome is Outcome.UNSATURATED and inside.rescue is allocators.Rescue.NONE
    np.testing.assert_array_equal(inside.thrust, [1.0, -1.0, 1.0 - ROUND_OFF])
    outside = one(beyond)
    assert outside.outcome is Outcome.TRUNCATED
    np.testing.assert_array_equal(outside.thrust, [1.0, 0.5, 0.0])


def test_a_batch_saturates_as_single_calls_do_with_asymmetric_bounds():
    rng = np.random.default_rng(8)
    for name in ("wpinv", "scale"):
        allocator = allocators.create(name, bounds=(-0.6, 0.9))
        plan = allocator.prepare([1.0, 0.5, 1.0, 1.0])
        demands = rng.uniform(-0.8, 0.8, size=(30, 3)) * rng.choice([0.2, 1.0], size=(30, 1))
        batch = plan.solve_many(demands)
        assert not batch.rescued.any() and all(f is None for f in batch.fallback)  # its own batch path
        for i, demand in enumerate(demands):
            single = plan.solve(demand)
            np.testing.assert_allclose(batch.thrust[i], single.thrust, rtol=0, atol=1e-15)  # BLAS order
            assert Outcome(int(batch.outcome[i])) is single.outcome
        assert len({Outcome(int(o)) for o in batch.outcome}) == 2  # saturated rows and unsaturated ones
        assert (batch.thrust.min(), batch.thrust.max()) == (-0.6, 0.9)


def test_truncation_clips_to_a_per_call_box_and_scaling_hands_it_to_the_exact_lp():
    demand, weights = np.array([0.3, -0.2, 0.1]), np.array([1.0, 1.0, 0.5, 1.0])
    lower, upper = np.array([-0.1, -0.3, 0.05, -0.2]), np.array([0.2, 0.1, 0.3, 0.05])
    plan = allocators.create("wpinv").prepare(weights)
    truncated = plan.solve(demand, lower=lower, upper=upper)
    np.testing.assert_array_equal(truncated.thrust, np.clip(plan.raw_thrust(demand), lower, upper))
    assert truncated.fallback is None
    scaled = allocators.create("scale").prepare(weights).solve(demand, lower=lower, upper=upper)
    assert scaled.fallback == "scale cannot honour per-call bounds: exact LP"
    exact = allocators.create("linf").allocate(demand, weights, lower=lower, upper=upper)
    np.testing.assert_allclose(scaled.thrust, exact.thrust, atol=1e-9)


def test_a_per_call_box_that_cuts_a_raw_thrust_inside_the_static_bounds_truncates_and_says_so():
    """The box, not the static band, decides the outcome: thruster 0's raw thrust is well inside [-1, 1]
    but above the box's upper side."""
    demand = np.array([0.2, 0.1, 0.05])
    plan = allocators.create("wpinv").prepare(np.ones(4))
    raw = plan.raw_thrust(demand)
    assert np.abs(raw).max() < 0.5
    lower, upper = np.full(4, -1.0), np.full(4, 1.0)
    upper[0] = raw[0] - 0.05
    result = plan.solve(demand, lower=lower, upper=upper)
    assert result.outcome is Outcome.TRUNCATED and result.fallback is None
    assert result.thrust[0] == upper[0]
    np.testing.assert_array_equal(result.thrust[1:], raw[1:])


@pytest.mark.parametrize("side", ["lower", "upper"])
@pytest.mark.parametrize("outside", [0.0, 0.5e-12])
def test_a_raw_thrust_on_a_box_edge_or_within_round_off_beyond_is_unsaturated_and_lands_on_it(side, outside):
    """ROUND_OFF (1e-12) of a per-call box's side counts as inside it: on the edge or half of that
    beyond, the outcome is ``unsaturated`` and the thrust is put onto the side, never beyond it."""
    demand = np.array([0.2, 0.1, 0.05])
    plan = allocators.create("wpinv").prepare(np.ones(4))
    raw = plan.raw_thrust(demand)
    lower, upper = np.full(4, -1.0), np.full(4, 1.0)
    if side == "lower":
        lower[0] = raw[0] + outside
    else:
        upper[0] = raw[0] - outside
    result = plan.solve(demand, lower=lower, upper=upper)
    assert result.outcome is Outcome.UNSATURATED and result.fallback is None
    assert np.all(result.thrust >= lower) and np.all(result.thrust <= upper)
    assert result.thrust[0] == (lower[0] if side == "lower" else upper[0])


def test_a_plan_s_map_is_read_only_and_dead_thrusters_get_exactly_nothing():
    plan = allocators.create("wpinv").prepare([1.0, 0.0, 1.0, 1.0])
    with pytest.raises(ValueError, match="read-only"):
        plan.map[0, 0] = 1.0
    result = plan.solve([0.2, 0.1, 0.05])
    assert result.thrust[1] == 0.0 and result.rescue is allocators.Rescue.NONE
    assert allocators.create("pinv").prepare([1.0, 0.0, 1.0, 1.0]).rank_deficient is False


def test_saturate_puts_round_off_onto_the_bound_and_codes_outcomes_as_int8():
    from allocators.pseudo_inverse import ROUND_OFF

    raw = np.array([[1.0 + ROUND_OFF, -(1.0 + ROUND_OFF), 0.5], [2.0, -0.5, 0.0]])
    for saturation in ("truncate", "scale"):
        limited, outcome = saturate(raw, saturation, -np.ones(3), np.ones(3))
        np.testing.assert_array_equal(limited[0], [1.0, -1.0, 0.5])
        assert (
            outcome.dtype == np.int8
            and outcome[0] == Outcome.UNSATURATED
            and outcome[1] != Outcome.UNSATURATED
        )


@pytest.mark.parametrize("name", ["wpinv", "scale", "pinv", "inverse"])
def test_the_control_loop_path_gives_the_checked_path_s_thrust(name):
    """plan._thrust, the hot path's own answer (plan.thrust would hide a broken one behind the safety
    net's checked call), equals plan.solve's thrust, saturated or not, with asymmetric bounds."""
    plan = allocators.create(name, bounds=(-0.7, 0.9)).prepare([1.0, 0.0, 0.5, 1.0])
    for demand in np.random.default_rng(4).uniform(-0.6, 0.6, size=(20, 3)):
        np.testing.assert_array_equal(plan._thrust(demand), plan.solve(demand).thrust)
        np.testing.assert_array_equal(plan.thrust(demand), plan.solve(demand).thrust)
