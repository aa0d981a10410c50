"""Property-based: for every allocator, any layout, any finite demand, any weights in [0, 1].

Thrust is finite and within [-1, 1]; ``achieved`` is B diag(w) thrust; ``feasible`` only when the demand is
met; the exact allocators meet every attainable demand; nothing raises but the documented input errors.
Layouts: 3 to 8 thrusters, 3 to 6 DOFs, generic, with two identical thrusters, or rank-deficient. Demands
span zero, tiny (1e-12) and huge (1e9) magnitudes; weights include dead (0) and nearly dead (1e-9 scale)
thrusters. The ``ci`` profile runs 300 examples per allocator; ``HYPOTHESIS_PROFILE=long`` runs 3000.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import allocators
from allocators.errors import AllocationInputError
from tests.oracles import linprog_linf

#: Allocators that must meet every attainable demand (the exact ones; QPSO and the paper's are heuristics).
EXACT = ("linf", "linf-cvxpy", "casadi", "direct", "qp", "qp-osqp")


@st.composite
def problems(draw: st.DrawFn) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    dofs = draw(st.integers(3, 6))
    thrusters = draw(st.integers(max(dofs, 3), 8))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    effectiveness = rng.normal(size=(dofs, thrusters))
    shape = draw(st.sampled_from(["generic", "repeated column", "dependent row"]))
    if shape == "repeated column":  # two thrusters side by side
        effectiveness[:, 1] = effectiveness[:, 0]
    elif shape == "dependent row":  # a rank-deficient layout: one DOF is a mix of two others
        effectiveness[-1] = effectiveness[0] - 0.5 * effectiveness[1]
    effectiveness /= np.sum(np.abs(effectiveness), axis=1, keepdims=True)
    magnitude = draw(st.sampled_from([0.0, 1e-12, 1e-3, 0.3, 1.0, 3.0, 1e9]))
    demand = rng.normal(size=dofs) * magnitude
    weights = rng.choice([0.0, 1.0, 0.5, 1e-9], size=thrusters) * rng.uniform(0.2, 1.0, size=thrusters)
    weights[weights > 0.9] = 1.0
    return effectiveness, weights, demand


@pytest.mark.parametrize("name", allocators.names())
@given(problem=problems())
def test_every_allocator_returns_bounded_consistent_thrust(name, problem):
    effectiveness, weights, demand = problem
    try:
        allocator = allocators.create(name, effectiveness)
        result = allocator.allocate(demand, weights)
    except AllocationInputError:
        return  # documented refusal (e.g. qpso-1d on a layout whose null space is not 1-D)
    assert np.all(np.isfinite(result.thrust))
    assert np.max(np.abs(result.thrust)) <= 1.0
    np.testing.assert_allclose(result.achieved, effectiveness @ (weights * result.thrust), atol=1e-12)
    assert result.feasible == (np.max(np.abs(result.achieved - demand)) <= allocator.tolerance)
    assert isinstance(result.status, str) and result.status
    if name in EXACT and linprog_linf(effectiveness, weights, demand) < 1.0 - 1e-6:
        assert result.feasible, f"{name} missed an attainable demand: {result.status}"
