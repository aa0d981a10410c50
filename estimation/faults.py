"""An online thruster-weight (fault) estimator: w_i in [0, 1] (Eq. 14) from commanded thrust and motion.

It knows nothing of the true fault schedule. It sees the state estimate [eta; nu] (from
``estimation.observer``) and the normalised thrust T commanded over each step, and knows the vehicle
as ``rhs(state, tau) -> state_dot`` plus the thrust-to-force map tau = scale * B diag(w) T (Eqs. 11,
16; B the k x m normalised effectiveness, ``scale`` the force per normalised unit, per DOF).

**Regression.** The model is nu' = a0(x) + G diag(T) w with a0(x) = rhs(x, 0)_nu the unforced
acceleration (-M^-1 (C nu + D nu + g)) and G = M^-1 diag(scale) B, the acceleration per unit thrust of
each healthy thruster. G is taken constant and read off ``rhs`` once, at the zero state (rigid-body
models with a constant M = M_RB + M_A, rigid body plus added mass, as in Fossen 2011). Differentiating
a noisy velocity is avoided with the generalised-momentum observer (De Luca & Mattone, ICRA 2005;
Haddadin, De Luca & Albu-Schaeffer, IEEE T-RO 33(6), 2017): with p = M nu and M constant, its residual obeys
r' = K_O (M^-1 tau_thrust - r), i.e. r is the thrusters' acceleration through the filter
L(s) = K_O / (s + K_O), computed from velocity increments only:

    r_{k+1} = beta r_k + (1 - beta) [(nu_{k+1} - nu_k) / dt - (a0(x_k) + a0(x_{k+1})) / 2],

beta = exp(-K_O dt) (the first difference times (1 - beta) / dt ~ K_O: noise is amplified by K_O, not
by 1 / dt). Passing the regressor through the SAME filter, Phi_{k+1} = beta Phi_k + (1 - beta) G diag(T_k),
keeps the regression exact for a constant w, transient included: r = Phi w (the filtered-regressor
idea of adaptive control). Each DOF's row is divided by the largest acceleration the thrusters can
give along it, sum_i |G_ji| (Eq. 11's normalisation), so that surge, sway and yaw weigh alike in any
units; a DOF no thruster reaches is left out.

**Recursive least squares** with exponential forgetting lambda = exp(-dt / memory) and a floor
(Ljung & Soederstroem 1983 for RLS with forgetting; the floor is the regularised forgetting that keeps
the information matrix bounded below, cf. the EFRA of Salgado, Goodwin & Middleton 1988):

    Lambda_k = lambda Lambda_{k-1} + (1 - lambda) Delta + Phi^T Phi,
    theta_k = theta_{k-1} + Lambda_k^-1 Phi^T (r - Phi theta_{k-1}),      w_hat_k = clip(theta_k, 0, 1).

The recursion runs on the unclamped theta and only its output is clamped to [0, 1]: clamping inside
would bias a healthy weight downwards (noise above 1 is cut off at once, noise below 1 is kept) and
break the least-squares balance between correlated weights.

Delta = diag(delta_i), delta_i = |G_i|^2 e^2 / (1 - lambda) with e = ``min_excitation``: the
information a thruster held at |T| = e alone gathers over one memory. **Excitation**: a thruster
commanded ~0 has a zero regressor column; its weight cannot be inferred, its w_i is not moved, and its
information decays to the floor delta_i instead of to zero, so there is no covariance wind-up. The
confidence is 1 - delta_i (Lambda^-1)_ii in [0, 1): 0 with no data, about 1/2 for a thruster held at
``min_excitation``, near 1 for a well excited one; it also falls when thrusts only ever excite one
combination of weights (B's null space: at one instant B diag(T) w is blind to it).

**Detection** (thresholds with hysteresis and an excitation condition): thruster i is declared faulty,
with a :class:`Detection` event, when its loss 1 - w_i has stayed above ``detect_loss`` for ``hold``
seconds with its confidence at least ``min_confidence``; the alarm clears (and re-arms) when the loss
falls below ``clear_loss`` with enough confidence. An unexcited thruster neither raises nor clears.

**Coupling with the observer.** Between measurements the state estimate follows the observer's model;
run that model on the ESTIMATED weights (tau = scale B diag(w_hat) T), so the model error the fault
causes vanishes as w_hat converges instead of biasing w_hat towards healthy.
"""

from __future__ import annotations

import importlib.util
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

Rhs = Callable[[np.ndarray, np.ndarray], np.ndarray]


@dataclass(frozen=True)
class FaultEstimatorSettings:
    """Configuration of :class:`ThrusterFaultEstimator` (times in s).

    Attributes
    ----------
    dt : float
        The update period (the control period).
    bandwidth : float
        K_O of the momentum observer, 1/s; K_O dt < 1.
    memory : float
        The forgetting time constant of the RLS, s; lambda = exp(-dt / memory).
    min_excitation : float
        The normalised thrust |T| in (0, 1] at which a lone thruster's confidence reaches about 1/2.
    detect_loss, clear_loss : float
        Hysteresis on the loss 1 - w_hat: raise above detect_loss, clear below clear_loss < detect_loss.
    hold : float
        How long the loss must stay above detect_loss before a detection, s.
    min_confidence : float
        The confidence in [0, 1) a thruster needs before its alarm may change.
    """

    dt: float = 0.01
    bandwidth: float = 2.0
    memory: float = 1.5
    min_excitation: float = 0.05
    detect_loss: float = 0.3
    clear_loss: float = 0.15
    hold: float = 0.2
    min_confidence: float = 0.5

    def __post_init__(self) -> None:
        for name in ("dt", "bandwidth", "memory", "min_excitation"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0.0):
                raise ValueError(f"FaultEstimatorSettings.{name} must be positive, got {value!r}")
        if not self.bandwidth * self.dt < 1.0:
            raise ValueError(
                f"bandwidth * dt must be < 1 (the observer's filter), got {self.bandwidth!r} * {self.dt!r}"
            )
        if not self.min_excitation <= 1.0:
            raise ValueError(f"min_excitation is a normalised thrust in (0, 1], got {self.min_excitation!r}")
        if not 0.0 < self.clear_loss < self.detect_loss < 1.0:
            raise ValueError(
                "need 0 < clear_loss < detect_loss < 1 (hysteresis), "
                f"got clear_loss={self.clear_loss!r}, detect_loss={self.detect_loss!r}"
            )
        if not (np.isfinite(self.hold) and self.hold >= 0.0):
            raise ValueError(f"FaultEstimatorSettings.hold must be non-negative, got {self.hold!r}")
        if not 0.0 <= self.min_confidence < 1.0:
            raise ValueError(f"min_confidence must lie in [0, 1), got {self.min_confidence!r}")


@dataclass(frozen=True)
class Detection:
    """Thruster ``thruster`` (0-based column of B) declared faulty at ``time`` s, with w_hat = ``weight``."""

    thruster: int
    time: float
    weight: float


@dataclass(frozen=True, eq=False)
class FaultEstimate:
    """The estimator's belief at ``time``.

    Attributes
    ----------
    time : float
        s.
    weights : ndarray (m,)
        w_hat in [0, 1] (Eq. 14).
    confidence : ndarray (m,)
        1 - delta_i (Lambda^-1)_ii in [0, 1): how much data supports each weight (module docstring).
    alarms : ndarray of bool (m,)
        Thrusters currently declared faulty.
    detections : tuple of Detection
        Every detection raised so far, in order.
    """

    time: float
    weights: np.ndarray
    confidence: np.ndarray
    alarms: np.ndarray
    detections: tuple[Detection, ...]


class ThrusterFaultEstimator:
    """The momentum-observer RLS of the module docstring; call :meth:`update` once per control step.

    Parameters
    ----------
    rhs : callable
        ``rhs(state, tau) -> state_dot`` with state = [eta; nu] (2k,), tau (k,) in physical units.
    effectiveness : array (k, m)
        B, the normalised effectiveness.
    scale : float or array (k,)
        Force per normalised unit: tau = scale * B diag(w) T.
    settings : FaultEstimatorSettings
    """

    def __init__(
        self,
        rhs: Rhs,
        effectiveness: np.ndarray,
        scale: float | np.ndarray,
        settings: FaultEstimatorSettings,
    ) -> None:
        b = np.asarray(effectiveness, dtype=float)
        if b.ndim != 2 or b.shape[1] < 1 or not np.all(np.isfinite(b)):
            raise ValueError(f"effectiveness must be a finite k x m matrix, got shape {b.shape}")
        dofs, thrusters = b.shape
        force = np.broadcast_to(np.asarray(scale, dtype=float), (dofs,))[:, None] * b
        zero = np.zeros(2 * dofs)
        drift = rhs(zero, np.zeros(dofs))[dofs:]
        gain = np.column_stack([rhs(zero, force[:, i])[dofs:] - drift for i in range(thrusters)])
        reach = np.sum(np.abs(gain), axis=1)
        self._rows = reach > 1e-12 * max(reach.max(), np.finfo(float).tiny)
        self._row_index = np.flatnonzero(self._rows)
        if not np.any(self._rows):
            raise ValueError("no thruster produces any acceleration: the weights are unobservable")
        self._rhs = rhs
        self._dofs = dofs
        self._state_shape = (2 * dofs,)
        self._gain = gain
        self._reach = reach[self._rows]
        self.settings = settings
        self._beta = np.exp(-settings.bandwidth * settings.dt)
        self._forget = np.exp(-settings.dt / settings.memory)
        normalised = gain[self._rows] / self._reach[:, None]
        self._floor = np.sum(normalised**2, axis=0) * settings.min_excitation**2 / (1.0 - self._forget)
        if np.any(self._floor <= 0.0):
            raise ValueError(
                f"thrusters {np.flatnonzero(self._floor <= 0.0).tolist()} produce no acceleration"
            )
        self._hold = round(settings.hold / settings.dt)
        self._floor_matrix = (1.0 - self._forget) * np.diag(self._floor)
        self._no_force = np.zeros(dofs)
        self._information = np.diag(self._floor)
        self._inverse = np.linalg.inv(self._information)
        self._unclamped = np.ones(thrusters)
        self._weights = np.ones(thrusters)
        self._residual = np.zeros(dofs)
        self._regressor = np.zeros((dofs, thrusters))
        self._previous: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self._alarms = np.zeros(thrusters, dtype=bool)
        self._above = np.zeros(thrusters, dtype=int)
        self._detections: tuple[Detection, ...] = ()

    def update(self, time: float, state: np.ndarray, thrust: np.ndarray) -> FaultEstimate:
        """Take the state estimate at ``time`` and the normalised ``thrust`` commanded from ``time`` on.

        The first call only records; each later call regresses the motion since the previous call on
        the thrust held in between.
        """
        x = np.asarray(state, dtype=float)
        command = np.asarray(thrust, dtype=float)
        if x.shape != self._state_shape or command.shape != self._weights.shape:
            raise ValueError(
                f"state must have shape ({2 * self._dofs},) and thrust {self._weights.shape}, "
                f"got {x.shape} and {command.shape}"
            )
        nu = x[self._dofs :]
        drift = self._rhs(x, self._no_force)[self._dofs :]
        if self._previous is not None:
            self._regress(nu, drift)
        self._previous = (nu.copy(), drift, command.copy())
        s = self.settings
        self._weights, confidence, self._above, raised, any_raised, self._alarms = _health(
            self._unclamped,
            self._inverse,
            self._floor,
            self._above,
            self._alarms,
            s.detect_loss,
            s.clear_loss,
            s.min_confidence,
            self._hold,
        )
        if any_raised:
            self._detections += tuple(
                Detection(int(i), float(time), float(self._weights[i])) for i in np.flatnonzero(raised)
            )
        # _health returns new arrays every step, so the estimate may hold them (read-only) uncopied
        return FaultEstimate(
            time,
            _read_only(self._weights),
            _read_only(confidence),
            _read_only(self._alarms),
            self._detections,
        )

    @property
    def regression(self) -> tuple[np.ndarray, np.ndarray]:
        """The last step's normalised regression (y (k',), Phi (k', m)): r = Phi w, per reachable DOF."""
        y = self._residual[self._rows] / self._reach
        return y, self._regressor[self._rows] / self._reach[:, None]

    @property
    def parameters(self) -> np.ndarray:
        """theta, the RLS's unclamped weights (w_hat is their clip to [0, 1])."""
        return _frozen(self._unclamped)

    def restart(self, thrusters: Sequence[int], parameters: np.ndarray) -> None:
        """Restart the RLS after a fault of ``thrusters`` (0-based columns of B) has been detected.

        Each detected thruster's information is cleared: its row and column of Lambda are set to those of
        the floor Delta (Lambda_ii = delta_i, no cross terms), as if nothing were known of w_i, so the next
        data move theta_i at once. The other thrusters keep their block of Lambda, which is the information
        the old data give them with the detected weights known at their old values, and take
        ``parameters`` (the estimate from before the fault, chosen by the caller) instead of their current
        theta, which the RLS has dragged towards explaining the fault with their columns. A detected
        thruster's theta keeps its current value. Used by ``fault_knowledge="identified"`` only
        (``closedloop.fault_knowledge.Identifier``); ``"estimated"`` never calls it.

        Parameters
        ----------
        thrusters : sequence of int
            The detected thrusters.
        parameters : array (m,)
            The theta to restart the others from; the detected thrusters' entries are ignored.
        """
        start = np.array(parameters, dtype=float)
        detected = np.asarray(thrusters, dtype=int)
        if start.shape != self._unclamped.shape or not np.all(np.isfinite(start)):
            raise ValueError(
                f"parameters must be finite with shape {self._unclamped.shape}, got {start.shape}"
            )
        if detected.ndim != 1 or np.any((detected < 0) | (detected >= start.size)):
            raise ValueError(f"thrusters must be columns of B in [0, {start.size}), got {thrusters!r}")
        start[detected] = self._unclamped[detected]
        information = self._information.copy()
        information[detected, :] = 0.0
        information[:, detected] = 0.0
        information[detected, detected] = self._floor[detected]
        self._information = information
        self._inverse = np.linalg.inv(information)
        self._unclamped = start

    def _regress(self, nu: np.ndarray, drift: np.ndarray) -> None:
        assert self._previous is not None  # update() regresses from the second sample on
        nu_old, drift_old, command = self._previous
        self._residual, self._regressor, self._information, self._inverse, self._unclamped = _recursion(
            nu,
            nu_old,
            drift,
            drift_old,
            self.settings.dt,
            command,
            self._residual,
            self._regressor,
            self._information,
            self._unclamped,
            self._gain,
            self._row_index,
            self._reach,
            self._beta,
            self._forget,
            self._floor_matrix,
        )


def _frozen(array: np.ndarray) -> np.ndarray:
    return _read_only(np.array(array))


def _read_only(array: np.ndarray) -> np.ndarray:
    array.setflags(write=False)
    return array


def _recursion(
    nu: np.ndarray,
    nu_old: np.ndarray,
    drift: np.ndarray,
    drift_old: np.ndarray,
    dt: float,
    command: np.ndarray,
    residual: np.ndarray,
    regressor: np.ndarray,
    information: np.ndarray,
    unclamped: np.ndarray,
    gain: np.ndarray,
    rows: np.ndarray,
    reach: np.ndarray,
    beta: float,
    forget: float,
    floor: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """One step of the module docstring's filtered regression and RLS: (r, Phi, Lambda, Lambda^-1, theta)
    after the velocity went from ``nu_old`` to ``nu`` in ``dt`` with the drifts a0 ``drift_old`` and
    ``drift`` under ``command``; ``rows`` the DOFs a thruster reaches, ``reach`` their normalisation,
    ``floor`` (1 - lambda) Delta. Plain numpy, compiled by numba when it is installed."""
    acceleration = (nu - nu_old) / dt - 0.5 * (drift + drift_old)
    residual = beta * residual + (1.0 - beta) * acceleration
    regressor = beta * regressor + (1.0 - beta) * (gain * command)
    y = residual[rows] / reach
    phi = regressor[rows] / reach.reshape(-1, 1)
    phi_t = np.ascontiguousarray(phi.T)
    information = forget * information + floor + np.dot(phi_t, phi)
    inverse = np.linalg.inv(information)  # for the step and the confidence alike
    unclamped = unclamped + np.dot(inverse, np.dot(phi_t, y - np.dot(phi, unclamped)))
    return residual, regressor, information, inverse, unclamped


def _health(
    unclamped: np.ndarray,
    inverse: np.ndarray,
    floor: np.ndarray,
    above: np.ndarray,
    alarms: np.ndarray,
    detect_loss: float,
    clear_loss: float,
    min_confidence: float,
    hold: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, bool, np.ndarray]:
    """The module docstring's w_hat = clip(theta, 0, 1), confidence 1 - delta_i (Lambda^-1)_ii and detection
    test: (w_hat, confidence, steps above detect_loss, alarms raised now, whether any was, alarms after
    this step), every array a new one. Plain numpy, compiled by numba when it is installed."""
    weights = np.clip(unclamped, 0.0, 1.0)
    confidence = np.clip(1.0 - floor * np.diag(inverse), 0.0, 1.0)
    loss = 1.0 - weights
    excited = confidence >= min_confidence
    above = np.where(excited & (loss > detect_loss), above + 1, 0)
    raised = ~alarms & (above > hold)
    cleared = alarms & excited & (loss < clear_loss)
    return weights, confidence, above, raised, bool(raised.any()), (alarms | raised) & ~cleared


if importlib.util.find_spec("numba") is not None:  # the optional extra: the same arithmetic, compiled
    import numba

    _recursion = numba.njit(cache=True)(_recursion)
    _health = numba.njit(cache=True)(_health)
