"""``metrics(run)``: how well one closed-loop run tracked, and what it cost the thrusters and allocator.

:func:`metrics` lists every key with its unit. The window of the RMS and max figures is the *final*
``window`` seconds, after the initial transient: 20 s by default, i.e. from t = 10 s on the paper's 30 s
runs, the time by which Sec. 5 says the accommodated loop has converged.

The columns are read through :class:`closedloop.schema.Columns`. A 6-DOF run also gets each position
axis and each attitude angle (roll, pitch, yaw; the frame's errors are wrapped to [-pi, pi)) over the
same window (wrapped again, by the same ``controllers.base.wrap_angle``, for frames built by hand); its
``e_pos`` is the 3-D position error.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from closedloop.schema import Columns
from controllers.base import wrap_angle

#: The position band of "tracking": errors below 5 cm.
BAND = 0.05
#: Demand components not met by more than this count as unmet by the plant.
APPLIED_TOLERANCE = 1e-6
#: A commanded thrust this close to a bound counts as at the bound.
AT_BOUND = 1e-9


def time_to_band(t: np.ndarray, error: np.ndarray, band: float = BAND) -> float:
    """The first time after which ``error`` stays below ``band`` until the end (NaN if it never does)."""
    outside = np.flatnonzero(error >= band)
    if outside.size == 0:
        return float(t[0])
    if outside[-1] == error.size - 1:
        return float("nan")
    return float(t[outside[-1] + 1])


#: 6-DOF runs: (key stem, error column, unit) per position axis and attitude angle.
POSE_AXES: tuple[tuple[str, str, str], ...] = (
    ("x", "e_x", "m"),
    ("y", "e_y", "m"),
    ("z", "e_z", "m"),
    ("roll", "e_phi", "rad"),
    ("pitch", "e_theta", "rad"),
    ("yaw", "e_psi", "rad"),
)


def pose_metrics(run: pd.DataFrame, inside: np.ndarray) -> dict[str, float]:
    """RMS and max abs error per position axis and attitude angle over the rows ``inside`` (6 DOF)."""
    found = {}
    for stem, column, unit in POSE_AXES:
        error = run[column].to_numpy()[inside]
        error = np.abs(wrap_angle(error) if unit == "rad" else error)  # idempotent on simulate's frames
        found[f"rms_{stem}_error"] = float(np.sqrt(np.mean(error**2)))
        found[f"max_{stem}_error"] = float(np.max(error))
    return found


def metrics(run: pd.DataFrame, window: float | None = 20.0, band: float = BAND) -> dict[str, float]:
    """The tracking, thrust and allocator figures of one :func:`closedloop.simulate` run.

    Parameters
    ----------
    run
        One run of :func:`closedloop.simulate` (its ``attrs["dt"]`` is the step).
    window
        The final ``window`` seconds over which the RMS and max errors are taken (``None``: the whole run).
    band
        The position band of ``time_to_band`` [m].

    Returns
    -------
    dict[str, float]
        One number per key; the last twelve only for a 6-DOF run:

        - ``rms_position_error`` [m]: sqrt(mean(e_pos^2)) over the window; e_pos = sqrt(e_x^2 + e_y^2)
          on Odin, the 3-D sqrt(e_x^2 + e_y^2 + e_z^2) in 6 DOF.
        - ``max_position_error`` [m]: max of e_pos over the window.
        - ``rms_heading_error`` [rad]: sqrt(mean(e_psi^2)) over the window.
        - ``max_heading_error`` [rad]: max abs(e_psi) over the window.
        - ``iae_position`` [m s]: integral of e_pos dt over the whole run (rectangle rule, step dt).
        - ``iae_heading`` [rad s]: integral of abs(e_psi) dt over the whole run.
        - ``time_to_band`` [s]: the first t after which e_pos stays below ``band`` to the end; NaN if never.
        - ``peak_thrust`` [T_m]: max over the run of max_i abs(T_i), normalised (1 is the thrust limit).
        - ``unmet_fraction`` [1]: share of steps the allocator itself reports its demand not met (not
          feasible).
        - ``unapplied_fraction`` [1]: share of steps where the vehicle really missed its demand,
          max_j abs(tau_j - applied_j) > 1e-6; without fault accommodation it is larger than the above,
          because the allocator believes the thrusters healthy.
        - ``allocator_time`` [s]: total time spent in ``Allocator.allocate``.
        - ``allocator_time_per_step`` [s]: its mean per step.
        - ``at_bound_fraction`` [1]: share of the window's steps with a commanded thrust within 1e-9 of
          a bound (``attrs["bounds"]``, which ``closedloop.simulate`` records; NaN without).
        - ``rms_x_error`` [m]: sqrt(mean(e_x^2)) over the window (6 DOF).
        - ``max_x_error`` [m]: max abs(e_x) over the window (6 DOF).
        - ``rms_y_error`` [m]: the same for e_y (6 DOF).
        - ``max_y_error`` [m]: max abs(e_y) over the window (6 DOF).
        - ``rms_z_error`` [m]: the same for e_z, depth, z down (6 DOF).
        - ``max_z_error`` [m]: max abs(e_z) over the window (6 DOF).
        - ``rms_roll_error`` [rad]: sqrt(mean(e_phi^2)), e_phi wrapped to (-pi, pi], over the window (6 DOF).
        - ``max_roll_error`` [rad]: max abs(e_phi) over the window (6 DOF).
        - ``rms_pitch_error`` [rad]: the same for e_theta (6 DOF).
        - ``max_pitch_error`` [rad]: max abs(e_theta) over the window (6 DOF).
        - ``rms_yaw_error`` [rad]: the same for e_psi, equal to ``rms_heading_error`` (6 DOF).
        - ``max_yaw_error`` [rad]: equal to ``max_heading_error`` (6 DOF).
    """
    t = run["t"].to_numpy()
    dt = float(run.attrs.get("dt", t[1] - t[0] if t.size > 1 else 0.0))
    e_pos, e_psi = run["e_pos"].to_numpy(), np.abs(run["e_psi"].to_numpy())
    inside = t >= t[-1] + dt - window - 1e-9 if window is not None else np.ones(t.size, dtype=bool)
    schema = Columns.of(run)
    demand = run[list(schema.force("demand"))].to_numpy()
    applied = run[list(schema.force("applied"))].to_numpy()
    thrust = run[list(schema.per_thruster("thrust"))].to_numpy()
    solve_time = run["solve_time"].to_numpy()
    return {
        "rms_position_error": float(np.sqrt(np.mean(e_pos[inside] ** 2))),
        "max_position_error": float(np.max(e_pos[inside])),
        "rms_heading_error": float(np.sqrt(np.mean(e_psi[inside] ** 2))),
        "max_heading_error": float(np.max(e_psi[inside])),
        "iae_position": float(np.sum(e_pos) * dt),
        "iae_heading": float(np.sum(e_psi) * dt),
        "time_to_band": time_to_band(t, e_pos, band),
        "peak_thrust": float(np.max(np.abs(thrust))),
        "unmet_fraction": float(np.mean(~run["feasible"].to_numpy(dtype=bool))),
        "unapplied_fraction": float(np.mean(np.max(np.abs(demand - applied), axis=1) > APPLIED_TOLERANCE)),
        "allocator_time": float(np.sum(solve_time)),
        "allocator_time_per_step": float(np.mean(solve_time)),
        "at_bound_fraction": at_bound_fraction(run, thrust[inside]),
        **(pose_metrics(run, inside) if schema.dofs == 6 else {}),
    }


def peak_utilisation(run: pd.DataFrame, thrust: np.ndarray) -> float:
    """max over the rows of ``thrust`` and its thrusters of T / upper (T >= 0) or T / lower, the bounds in
    ``attrs["bounds"]``; NaN without them."""
    if "bounds" not in run.attrs:
        return float("nan")
    lower, upper = (np.asarray(b, dtype=float) for b in run.attrs["bounds"])
    return float(np.max(np.where(thrust >= 0.0, thrust / upper, thrust / lower), initial=0.0))


def at_bound_fraction(run: pd.DataFrame, thrust: np.ndarray) -> float:
    """Share of the rows of ``thrust`` with some thrust within :data:`AT_BOUND` of ``attrs["bounds"]``."""
    if "bounds" not in run.attrs:
        return float("nan")
    lower, upper = (np.asarray(b, dtype=float) for b in run.attrs["bounds"])
    at_bound = np.any((thrust <= lower + AT_BOUND) | (thrust >= upper - AT_BOUND), axis=1)
    return float(np.mean(at_bound))
