"""Input checks at the public boundary: shapes, finiteness, weight range (Eq. 14)."""

from __future__ import annotations

import numpy as np

from allocators.errors import EffectivenessError, NonFiniteError, ShapeError, WeightError


def _as_float(values: object, what: str) -> np.ndarray:
    try:
        array = np.array(values, dtype=float)  # a copy: results must not share memory with the input
    except (TypeError, ValueError) as exc:
        raise ShapeError(f"{what} must be numeric, got {values!r}") from exc
    if not np.isfinite(array).all():
        raise NonFiniteError(f"{what} contains NaN or infinity: {array}")
    return array


def check_effectiveness(effectiveness: object) -> np.ndarray:
    """A finite k x m matrix with 1 <= k <= m and no all-zero row (a DOF no thruster can move)."""
    matrix = _as_float(effectiveness, "effectiveness")
    if matrix.ndim != 2 or matrix.size == 0:
        raise ShapeError(f"effectiveness must be a 2-D k x m matrix, got shape {matrix.shape}")
    k, m = matrix.shape
    if k > m:
        raise EffectivenessError(
            f"effectiveness has more DOFs (k={k}) than thrusters (m={m}): the vehicle is not over-actuated"
        )
    if np.any(np.all(matrix == 0.0, axis=1)):
        raise EffectivenessError("effectiveness has an all-zero row: no thruster acts on that DOF")
    matrix = matrix.copy()
    matrix.setflags(write=False)
    return matrix


def check_demand(demand: object, dofs: int) -> np.ndarray:
    """A finite vector of length k (the normalised tau of Eq. 12)."""
    vector = _as_float(demand, "demand")
    if vector.shape != (dofs,):
        raise ShapeError(f"demand must have shape ({dofs},), got {vector.shape}")
    return vector


def check_demands(demands: object, dofs: int) -> np.ndarray:
    """A finite N x k array of demands, one per row."""
    array = _as_float(demands, "demands")
    if array.ndim != 2 or array.shape[1] != dofs:
        raise ShapeError(f"demands must have shape (N, {dofs}), got {array.shape}")
    return array


def check_weights(weights: object | None, thrusters: int, rows: int | None = None) -> np.ndarray:
    """Weights w_i in [0, 1] (Eq. 14); ``None`` means all healthy.

    With ``rows`` given, a (m,) vector is broadcast to (rows, m) and a (rows, m) array is accepted.
    """
    array = np.ones(thrusters) if weights is None else _as_float(weights, "weights")
    allowed = [(thrusters,)] if rows is None else [(thrusters,), (rows, thrusters)]
    if array.shape not in allowed:
        raise ShapeError(f"weights must have shape {' or '.join(map(str, allowed))}, got {array.shape}")
    if array.size and (array.min() < 0.0 or array.max() > 1.0):
        raise WeightError(f"weights must lie in [0, 1] (Eq. 14), got {array}")
    if rows is not None:
        array = np.broadcast_to(array, (rows, thrusters))
    return array
