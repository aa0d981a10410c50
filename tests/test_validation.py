"""Bad input at the public boundary: a specific exception whose message names the problem."""

from __future__ import annotations

import numpy as np
import pytest

import allocators
from allocators.errors import (
    AllocationInputError,
    EffectivenessError,
    NonFiniteError,
    OptionError,
    ShapeError,
    UnknownAllocatorError,
    WeightError,
)


@pytest.fixture(scope="module")
def linf():
    return allocators.create("linf")


@pytest.mark.parametrize(
    ("demand", "weights", "error", "words"),
    [
        ([0.1, 0.2], None, ShapeError, "shape (3,)"),
        ([[0.1, 0.2, 0.3]], None, ShapeError, "shape (3,)"),
        ([0.1, np.nan, 0.3], None, NonFiniteError, "NaN"),
        ([0.1, np.inf, 0.3], None, NonFiniteError, "infinity"),
        (["a", 0.2, 0.3], None, ShapeError, "numeric"),
        ([0.1, 0.2, 0.3], [1, 1, 1], ShapeError, "weights must have shape (4,)"),
        ([0.1, 0.2, 0.3], [1, 1, 1.5, 1], WeightError, "[0, 1]"),
        ([0.1, 0.2, 0.3], [1, -0.1, 1, 1], WeightError, "[0, 1]"),
        ([0.1, 0.2, 0.3], [1, np.nan, 1, 1], NonFiniteError, "weights"),
    ],
)
def test_bad_demand_or_weights_raise_a_named_error(linf, demand, weights, error, words):
    with pytest.raises(error) as caught:
        linf.allocate(demand, weights)
    assert words in str(caught.value)
    assert isinstance(caught.value, AllocationInputError)


@pytest.mark.parametrize(
    ("effectiveness", "error", "words"),
    [
        (np.ones((4, 3)), EffectivenessError, "more DOFs (k=4) than thrusters (m=3)"),
        (np.array([[1.0, np.nan], [0.0, 1.0]]), NonFiniteError, "effectiveness"),
        (np.ones(4), ShapeError, "2-D"),
        (np.array([[1.0, 1.0], [0.0, 0.0]]), EffectivenessError, "all-zero row"),
    ],
)
def test_bad_effectiveness_is_refused_at_construction(effectiveness, error, words):
    with pytest.raises(error) as caught:
        allocators.create("linf", effectiveness)
    assert words in str(caught.value)


def test_batch_weights_must_be_one_vector_or_one_per_row(linf):
    with pytest.raises(ShapeError, match=r"\(4,\) or \(5, 4\)"):
        linf.allocate_many(np.zeros((5, 3)), np.ones((4, 4)))


def test_unknown_allocator_lists_the_valid_names():
    with pytest.raises(UnknownAllocatorError) as caught:
        allocators.create("qpso2")
    message = str(caught.value)
    assert "qpso2" in message
    for name in ("linf", "wpinv", "hybrid", "qp-osqp"):
        assert name in message


def test_unknown_option_is_an_option_error():
    with pytest.raises(OptionError, match="wpinv"):
        allocators.create("wpinv", colour="red")


def test_bad_option_value_names_the_choices():
    with pytest.raises(OptionError, match="truncate, scale"):
        allocators.create("scale", saturation="squash")


@pytest.mark.parametrize(
    ("name", "options"), [("linf", {"tolerance": -1.0}), ("wpinv", {"tolerance": np.nan})]
)
def test_a_tolerance_that_would_make_feasible_meaningless_is_refused(name, options):
    with pytest.raises(OptionError, match="tolerance"):
        allocators.create(name, **options)


@pytest.mark.parametrize("max_scale", [0.0, -2.0, np.inf])
def test_direct_allocation_needs_a_positive_finite_cap_on_lambda(max_scale):
    with pytest.raises(OptionError, match="max_scale"):
        allocators.create("direct", max_scale=max_scale)
