"""``casadi``: the minimum-l-infinity LP (default) or the slack QP through a CasADi ``conic`` Function.

* ``problem="lp"``: min t s.t. U_r^T B W T = U_r^T tau, -t <= T_i <= t over the live thrusters (the LP of
  :func:`allocators.linf.linf_lp_constraints`, with ``linf``'s plan around it: projection on range(B W),
  refinement onto B W T = tau, direction preserved outside the attainable set). Plugin ``highs``: a
  simplex method, so the answer is a vertex, exact to round-off (qpOASES also takes LPs but is an
  active-set QP method; clp, also shipped, returned 1.36 instead of 0.826667 on Table 1 through this
  interface).
* ``problem="qp"``: the slack QP of :mod:`allocators.solvers.slack_qp`; plugin ``qpoases``.

The matrices are inputs of a ``conic`` Function, not baked into it, so one Function serves every weight
pattern of the same shape (the LP's shape depends on the live thrusters and the rank of B W). It is
called through ``Function.buffer()``: the arguments are numpy arrays whose memory the buffer reads
directly, written in place per call, which avoids casadi's ~20 us conversion per argument
(docs/solver-facts.md). The buffer holds raw pointers, so those arrays live exactly as long as it does.
Plugins in the PyPI wheel include highs, qpoases, osqp, proxqp, daqp, hpipm, qrqp and cbc.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Literal

import casadi as ca
import numpy as np

from allocators.base import Allocator, Solution
from allocators.errors import OptionError, SolverUnavailableError
from allocators.linf import Linf, LinfPlan, linf_fallback, linf_lp_constraints
from allocators.solvers.slack_qp import SLACK_PENALTY, SlackQP

Problem = Literal["lp", "qp"]
PROBLEMS: tuple[str, ...] = ("lp", "qp")
DEFAULT_PLUGINS: dict[str, str] = {"lp": "highs", "qp": "qpoases"}
#: Options that keep a plugin quiet; other plugins get only ``print_time`` False (pass ``plugin_options``).
QUIET: dict[str, dict[str, Any]] = {
    "highs": {"highs": {"output_flag": False}},
    "qpoases": {"printLevel": "none"},
    "osqp": {"osqp": {"verbose": False}},
}


class BufferedConic:
    """One ``ca.conic`` Function evaluated through its ``Function.buffer()`` on numpy arrays kept here.

    ``inputs`` maps the conic input names (h, g, a, lba, uba, lbx, ubx) to arrays of their nonzeros; write
    into them, then call :meth:`solve`. ``loaded`` records what data the arrays currently describe.
    """

    def __init__(self, plugin: str, options: Mapping[str, Any], hessian: ca.Sparsity, rows: int) -> None:
        columns = hessian.size1()
        self.function = ca.conic(
            "allocation", plugin, {"h": hessian, "a": ca.Sparsity.dense(rows, columns)}, dict(options)
        )
        fills = {"h": 0.0, "g": 0.0, "a": 0.0, "lba": -np.inf, "uba": np.inf, "lbx": -np.inf, "ubx": np.inf}
        self.inputs = {
            name: np.full(self.function.nnz_in(name), fill)
            for name, fill in fills.items()
            if self.function.nnz_in(name)
        }
        self.solution = np.zeros(columns)
        self.loaded: object = None
        self._buffer, self._evaluate = self.function.buffer()
        for name, values in self.inputs.items():
            self._buffer.set_arg(self.function.index_in(name), memoryview(values))
        self._buffer.set_res(self.function.index_out("x"), memoryview(self.solution))

    def solve(self) -> tuple[np.ndarray | None, str, int]:
        """Run the solver on the current inputs: (x or None on failure, the plugin's status, iterations)."""
        self._evaluate()
        stats = self._buffer.stats()
        iterations = int(max(stats.get("simplex_iteration_count", 0), stats.get("iter_count", 0), 0))
        x = self.solution.copy() if stats["success"] else None
        return x, str(stats["return_status"]), iterations


class Casadi(Allocator):
    """The min-l-inf LP (``problem="lp"``, HiGHS) or the slack QP (``problem="qp"``, qpOASES) via CasADi.

    ``plugin`` overrides the conic plugin, ``plugin_options`` its options, ``rho`` the QP's slack penalty.
    A failed solve is replaced by the exact ``linf`` answer, the status naming the plugin's complaint.
    """

    name = "casadi"

    def __init__(
        self,
        effectiveness: np.ndarray | None = None,
        *,
        problem: Problem = "lp",
        plugin: str | None = None,
        plugin_options: Mapping[str, Any] | None = None,
        rho: float | None = None,
        tolerance: float = 1e-6,
    ) -> None:
        super().__init__(effectiveness, tolerance=tolerance)
        if problem not in PROBLEMS:
            raise OptionError(f"unknown problem {problem!r}; choose one of {', '.join(PROBLEMS)}")
        if rho is not None and problem != "qp":
            raise OptionError("rho (the slack penalty) applies to problem='qp' only")
        self.problem: Problem = problem
        self.plugin = DEFAULT_PLUGINS[problem] if plugin is None else plugin
        if not ca.has_conic(self.plugin):
            raise SolverUnavailableError(
                f"this casadi build has no conic plugin {self.plugin!r}; the PyPI wheel ships highs, "
                "qpoases, osqp, proxqp, daqp, hpipm, qrqp and cbc (pip install 'casadi>=3.6')"
            )
        self.options: dict[str, Any] = {"print_time": False, "error_on_fail": False}
        self.options.update(QUIET.get(self.plugin, {}))
        for key, value in (plugin_options or {}).items():  # a plugin's own dict (e.g. "highs") is merged
            merge = isinstance(value, Mapping) and isinstance(self.options.get(key), Mapping)
            self.options[key] = {**self.options[key], **value} if merge else value
        self._linf = Linf(self.effectiveness)
        self._lps: dict[tuple[int, int], BufferedConic] = {}
        if problem == "qp":
            self.qp = SlackQP(self.effectiveness, SLACK_PENALTY if rho is None else float(rho))
            size = self.thrusters + self.dofs
            self._qp = BufferedConic(self.plugin, self.options, ca.Sparsity.diag(size), self.dofs)
            self._qp.inputs["h"][:] = self.qp.hessian_diagonal

    def _solve(self, demand: np.ndarray, weights: np.ndarray) -> Solution:
        if self.problem == "qp":
            return self._solve_qp(demand, weights)
        return self._linf.plan(weights).solve(demand, self._minimise)

    def _minimise(self, plan: LinfPlan, tau: np.ndarray) -> tuple[np.ndarray, str, int]:
        lp = self._lp(plan)
        rhs = plan.range_basis.T @ tau
        lp.inputs["lba"][: rhs.size] = rhs
        lp.inputs["uba"][: rhs.size] = rhs
        x, status, iterations = lp.solve()
        if x is None:
            return plan.fallback(tau, f"casadi {self.plugin} {status}")
        return plan.refine(x[:-1], tau), "optimal", iterations

    def _lp(self, plan: LinfPlan) -> BufferedConic:
        """The LP Function for the plan's shape (one per shape), loaded with the plan's matrix."""
        r, n = plan.rows.shape
        if (r, n) not in self._lps:
            lp = BufferedConic(self.plugin, self.options, ca.Sparsity(n + 1, n + 1), r + 2 * n)
            lp.inputs["g"][-1] = 1.0
            lp.inputs["uba"][r:] = 0.0
            self._lps[r, n] = lp
        lp = self._lps[r, n]
        if lp.loaded is not plan:
            lp.inputs["a"][:] = linf_lp_constraints(plan.rows).toarray().ravel(order="F")
            lp.loaded = plan
        return lp

    def _solve_qp(self, demand: np.ndarray, weights: np.ndarray) -> Solution:
        qp = self._qp
        key = weights.tobytes()
        if qp.loaded != key:
            qp.inputs["a"][:] = self.qp.equality(weights).ravel(order="F")
            qp.inputs["lbx"][:], qp.inputs["ubx"][:] = self.qp.bounds(weights)
            qp.loaded = key
        qp.inputs["lba"][:] = demand
        qp.inputs["uba"][:] = demand
        x, status, iterations = qp.solve()
        if x is None:
            return linf_fallback(self._linf.plan(weights), demand, f"casadi {self.plugin} {status}")
        return Solution(self.qp.thrust(x, weights, demand), "optimal", iterations)
