"""What the allocator is told about the thrusters' health: the truth, nothing, or an online estimate.

``simulate(..., fault_knowledge=...)``:

* ``"true"``: the allocator is told the true weights W(t_k) at once (the paper's fault accommodation);
* ``"none"``: it is told the thrusters are healthy, W = I, while the plant keeps its faults (the
  paper's runs without fault accommodation);
* ``"estimated"``: it is told the weights estimated online by ``estimation.faults`` from the state the
  controller sees (the observer's estimate under sensing conditions) and the thrust it commanded; it
  starts from W = I and learns a fault only from the motion it causes. The allocator is re-planned
  only when the estimate has moved by more than :data:`RECONFIGURE` in some weight since it was last
  told (a deadband): a new weight vector costs a new plan, several calls' worth on a cached one
  (``python -m benchmarks.speed`` measures both), and changes of 2 % of a thruster's thrust are within
  the estimate's own noise.
* ``"identified"``: the same regression, built to be run with null-space excitation
  (``simulate(..., excitation=...)``, :mod:`allocators.excitation`): the estimator is fed the thrust
  the motors deliver by the identified thruster response (the conditions' lag and rate limit replayed
  on the commands, :func:`plant.thruster_dynamics.respond`) instead of the command; its RLS has a lower
  information floor (:data:`IDENTIFIED_MIN_EXCITATION`), since excitation keeps every thruster moving;
  it reports the ratios of the RLS's parameters within each null-space group of thrusters
  (:func:`null_space_groups`, :func:`normalised`); and detection needs
  the residual to point along the thruster's own column, and no alarm is raised in the start-up
  transient (:mod:`estimation.isolation`); a detection that the thruster's column explains restarts
  the RLS (:class:`Identifier`: that thruster's information cleared, the others' parameters set back
  to their values from before its fault).
  ``"estimated"`` is left exactly as it was.

What the estimator cannot tell apart, measured (``tests/test_conditions.py``): it knows the vehicle only
through the controller's model, so an unmodelled force reads as a thruster fault. With the lab tank's
quadratic drag, a healthy vehicle at 0.8 m/s (drag 1.6 times the linear model's) has all four thrusters
flagged at about 1 / 1.6; at 0.3 m/s (drag 0.6 times) the estimates are clipped at 1 and nothing is
flagged. On a steady manoeuvre the thrusts barely change, so the motion fixes only B diag(T) w, k numbers
for m weights: on the circle after 10 s the estimate settles on weights that explain the motion but are
not the true ones (w_hat = 0.17, 0.48, 0.85, 1 against 1, 0.75, 0.5, 1, ideal conditions, T_m = 80 N).

Per step k the loop asks :meth:`FaultKnowledge.weights` (what the allocator uses at t_k), allocates,
then calls :meth:`FaultKnowledge.update` with the state seen at t_k and the thrust commanded from t_k
on; the estimate it returns is used from step k + 1 (causal, one step behind). Estimator settings are
``estimation.faults``' defaults with the loop's dt.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import replace
from typing import Any, Literal

import numpy as np
from scipy.sparse.csgraph import connected_components

from allocators import rank
from plant.thruster_dynamics import ThrusterModel, respond

Knowledge = Literal["true", "none", "estimated", "identified"]
KNOWLEDGE: tuple[str, ...] = ("true", "none", "estimated", "identified")
Rhs = Callable[[np.ndarray, np.ndarray], np.ndarray]
#: The deadband [1] on the estimated weights before the allocator is told new ones.
RECONFIGURE = 0.02
#: The RLS's ``min_excitation`` for ``"identified"`` (``"estimated"``: 0.05): the information floor is
#: lower, since the excitation keeps every thruster moving (a choice).
IDENTIFIED_MIN_EXCITATION = 0.02


def detection_thresholds() -> tuple[float, float]:
    """(detect_loss, clear_loss) of the estimators' detection test (``FaultEstimatorSettings``' defaults)."""
    from estimation import FaultEstimatorSettings

    settings = FaultEstimatorSettings()
    return settings.detect_loss, settings.clear_loss


def check_knowledge(fault_knowledge: str) -> str:
    """``fault_knowledge`` if it is one of :data:`KNOWLEDGE`.

    Raises
    ------
    ValueError
        Otherwise, listing the valid values.
    """
    if fault_knowledge not in KNOWLEDGE:
        raise ValueError(f"unknown fault_knowledge {fault_knowledge!r}; choose one of {', '.join(KNOWLEDGE)}")
    return fault_knowledge


class FaultKnowledge:
    """The weights told to the allocator, step by step (module docstring).

    Parameters
    ----------
    knowledge : str
        ``"true"``, ``"none"`` or ``"estimated"``.
    true_weights : array (N, m)
        W(t_k) of the plant, per step.
    rhs, effectiveness, scale, dt
        The controller's model, B, the force per normalised unit and the step, for ``"estimated"``.
    thrusters : ThrusterModel, optional
        The thrusters' identified response, replayed on the commands for ``"identified"``.
    bounds : (lower, upper), optional
        The thrust bounds of that replay.
    """

    def __init__(
        self,
        knowledge: str,
        true_weights: np.ndarray,
        rhs: Rhs,
        effectiveness: np.ndarray,
        scale: np.ndarray | float,
        dt: float,
        thrusters: ThrusterModel | None = None,
        bounds: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> None:
        self.knowledge = knowledge
        self._true = true_weights
        self._current = np.ones(true_weights.shape[1])
        self._told = np.ones(true_weights.shape[1])
        self._confidence = np.zeros(true_weights.shape[1])
        self._estimator: Any = None
        self._detections: tuple[Any, ...] = ()
        if knowledge == "estimated":
            from estimation import FaultEstimatorSettings, ThrusterFaultEstimator

            self._estimator = ThrusterFaultEstimator(rhs, effectiveness, scale, FaultEstimatorSettings(dt=dt))
        self._identifier: Identifier | None = None
        if knowledge == "identified":
            self._identifier = Identifier(rhs, effectiveness, scale, dt, thrusters, bounds)

    def weights(self, step: int) -> np.ndarray:
        """The weights the allocator is told at step k."""
        if self.knowledge == "true":
            return self._true[step]
        if self.knowledge == "none":
            return np.ones(self._true.shape[1])
        if np.abs(self._current - self._told).max() > RECONFIGURE:
            self._told = self._current
        return self._told

    @property
    def estimate(self) -> np.ndarray:
        """The estimator's latest weights w_hat (ones unless ``"estimated"``), before the deadband."""
        return self._current

    def update(self, time: float, state: np.ndarray, thrust: np.ndarray) -> None:
        """Feed the estimator the state seen at ``time`` and the thrust commanded from then on."""
        if self._identifier is not None:
            estimate = self._identifier.update(time, state, thrust)
        elif self._estimator is not None:
            estimate = self._estimator.update(time, state, thrust)
        else:
            return
        self._current = estimate.weights  # read-only arrays, new at every update: kept without a copy
        self._confidence = estimate.confidence
        self._detections = estimate.detections

    @property
    def confidence(self) -> np.ndarray:
        """The estimator's confidence per thruster (zeros unless ``"estimated"``)."""
        return self._confidence

    @property
    def detections(self) -> list[dict[str, float]]:
        """Every detection so far as ``{"thruster": i (1-based), "time": s, "weight": w_hat}``."""
        return [{"thruster": d.thruster + 1, "time": d.time, "weight": d.weight} for d in self._detections]


class Identifier:
    """``"identified"``'s estimator (module docstring): the RLS of ``estimation.faults`` on the replayed
    motors' thrust, with the isolating detector of ``estimation.isolation``, restarted on a detection.

    **Restart on a detection.** When one thruster dies, the RLS explains the new residual with every
    thruster whose regressor column is alike: on the Heavy the four verticals hold equal thrust, and all
    four parameters fall to 0.4-0.55 within a second of thruster 5's death, although three are healthy
    (the README's issue-18 section). Forgetting alone brings them back only over several memories, and
    at station keeping nothing brings back a common factor on a null-space group (:func:`null_space_groups`).
    Once the isolating detector has named the faulty thruster i, which column changed is known, so the
    RLS is restarted (:meth:`estimation.ThrusterFaultEstimator.restart`): i's information is cleared, so
    its parameter re-adapts at once, and every other parameter goes back to its value at the last step
    at which w_hat_i still read healthy by the detector's own hysteresis (loss 1 - w_hat_i below
    ``clear_loss``), before the drag began. Only steps from the end of the detector's start-up
    (``IsolationSettings.warmup``) count: before it the estimate is the start-up transient, no
    pre-fault estimate, so a thruster not read healthy since then (dead from the start) restarts with
    the others' parameters as they are.

    The restart needs evidence that column i alone explains the change: more than 1 / k' of the recent
    innovation energy (:meth:`estimation.isolation.IsolatingDetector.explained_share`; k' the DOFs the
    thrusters reach), the share one column gets on average from a persistent residual of random
    direction, such as an unmodelled force (a choice of level). Measured on the tuning seed 0 (lab tank,
    ``identified`` with excitation, the restart ungated): the Heavy's false alarms had 0.05-0.11, its
    true detections 0.42-0.60 (k' = 6); most of Odin's detections had less than 1 / 3, three of its
    weights changing at once at 10 s. A detection below the level stays an alarm but does not restart
    the RLS: clearing a healthy thruster's information, or rolling the others back over a change of
    several thrusters, made the estimate worse (on Odin it set off further false alarms). The restart
    is RLS covariance resetting on a detected change (Goodwin & Sin 1984, *Adaptive Filtering,
    Prediction and Control*; Gustafsson 2000, *Adaptive Filtering and Change Detection*), confined to
    the isolated parameter.

    Parameters
    ----------
    rhs, effectiveness, scale, dt
        As :class:`FaultKnowledge`.
    thrusters : ThrusterModel or None
        The thrusters' identified response replayed on the commands (None: the commands themselves).
    bounds : (lower, upper) or None
        The thrust bounds of that replay.
    restart : bool
        Restart the RLS on each detection (above); False keeps the plain RLS.
    """

    def __init__(
        self,
        rhs: Rhs,
        effectiveness: np.ndarray,
        scale: np.ndarray | float,
        dt: float,
        thrusters: ThrusterModel | None,
        bounds: tuple[np.ndarray, np.ndarray] | None,
        restart: bool = True,
    ) -> None:
        from estimation import FaultEstimatorSettings, ThrusterFaultEstimator
        from estimation.isolation import IsolatingDetector, IsolationSettings

        settings = FaultEstimatorSettings(dt=dt, min_excitation=IDENTIFIED_MIN_EXCITATION)
        isolation = IsolationSettings()
        self._rls = ThrusterFaultEstimator(rhs, effectiveness, scale, settings)
        m = effectiveness.shape[1]
        self._detector = IsolatingDetector(m, settings, isolation)
        self._groups = null_space_groups(effectiveness)
        self._thrusters = thrusters
        self._bounds = bounds
        self._motors = np.zeros(m)
        self._dt = dt
        self._restart = restart
        self._warmup = isolation.warmup
        self._healthy = 1.0 - settings.clear_loss
        # per thruster i: theta at the last step after the warm-up at which w_hat_i read healthy, and when
        self._before = np.ones((m, m))
        self._before_time = np.full(m, -np.inf)

    def update(self, time: float, state: np.ndarray, thrust: np.ndarray) -> Any:
        """One step: replay the motors, regress, test, restart on a new detection; the estimate with the
        detector's alarms."""
        if self._thrusters is not None:
            low, high = self._bounds if self._bounds is not None else (None, None)
            self._motors = respond(thrust, self._motors, self._dt, self._thrusters, low, high)
        else:
            self._motors = np.asarray(thrust, dtype=float)
        prior = self._rls.parameters
        estimate = self._rls.update(time, state, self._motors)
        weights = normalised(self._rls.parameters, self._groups)
        y, phi = self._rls.regression
        known = len(self._detector.detections)
        alarms = self._detector.update(time, weights, estimate.confidence, y - phi @ prior, phi)
        if self._restart:
            new = self._detector.detections[known:]
            raised: list[int] = []
            if new:  # the explained share is needed only on a new detection
                share = self._detector.explained_share()
                raised = [d.thruster for d in new if share[d.thruster] > 1.0 / y.size]
            if raised:
                weights = self._restarted(raised)
            elif time >= self._warmup:
                healthy = weights >= self._healthy
                self._before[healthy] = self._rls.parameters
                self._before_time[healthy] = time
        return replace(
            estimate, weights=_read_only(weights), alarms=alarms, detections=self._detector.detections
        )

    def _restarted(self, raised: list[int]) -> np.ndarray:
        """Restart the RLS on the thrusters ``raised`` now (class docstring); the new weights. With several
        at once, the others go back to the earliest of their last healthy steps (before every one's fault)."""
        first = min(raised, key=lambda i: self._before_time[i])
        if np.isfinite(self._before_time[first]):
            self._rls.restart(raised, self._before[first])
        else:  # one of them never read healthy after the warm-up: no pre-fault estimate to go back to
            self._rls.restart(raised, self._rls.parameters)
        return normalised(self._rls.parameters, self._groups)


def normalised(parameters: np.ndarray, groups: Sequence[np.ndarray] | None = None) -> np.ndarray:
    """w_hat_i = clip(theta_i / max_{k in g(i)} theta_k, 0, 1): the strongest thruster of each group is
    taken as healthy.

    ``groups`` partitions the thrusters (:func:`null_space_groups`; default: one group of all). A drag
    model that is off by a factor (the lab tank's quadratic drag against the linear model: theta = 1.8 on
    every healthy thruster of the Heavy's helix, seed 0) scales every theta of a group alike; at a steady
    speed no thrust pattern tells that from a common loss of the group's thrusters, so ``"identified"``
    assumes at least one thruster per group is healthy and reads only the ratios within it. If no theta
    of a group is positive, the group's weights are 0.
    """
    theta = np.asarray(parameters, dtype=float)
    out = np.zeros_like(theta)
    for group in [np.arange(theta.size)] if groups is None else groups:
        top = float(np.max(theta[group]))
        if top > 0.0:
            out[group] = np.clip(theta[group] / top, 0.0, 1.0)
    return out


def null_space_groups(effectiveness: np.ndarray, tol: float = 1e-9) -> list[np.ndarray]:
    """The finest partition of the thrusters into groups whose null spaces of B add up to B's.

    Thrusters i and k share a group when P_ik != 0 (|P_ik| > ``tol``), P = N N^T the orthogonal projector
    onto null(B) (basis-free: any orthonormal basis N gives the same P), and groups are the connected
    components of that graph. If some thruster lies outside null(B)'s support (P_ii = 0: no excitation
    moves it, as for a square B), a group of its own would always read 1, so then the partition is one
    group of all thrusters (the global ratio, as before).

    Why this is the unit of :func:`normalised`. The RLS sees r = G diag(T) w (``estimation.faults``) with
    T = T_0 + n(t): the steady thrust T_0 and the excitation n(t) = diag(w_hat)^-1 N a(t) in the null space
    of B diag(w_hat) (``allocators.excitation``). An error delta = theta - w moves r by G diag(T) delta; on
    the excitation part G diag(delta) n = G diag(delta / w_hat) N a, which vanishes for every a exactly when
    B diag(delta / w_hat) N = 0. With delta = alpha_g w_hat on a group g whose null space N_g is one block
    of N (P_ik = 0 across groups), B diag(1_g) N = B_g N_g = B N = 0: scaling a group's weights by a
    common factor is invisible to the excitation, and only the steady part, alpha_g B_g diag(T_0,g) w_g,
    the wrench the group holds, tells it. At station keeping the Heavy's horizontals hold almost none
    (and an unmodelled drag reads as a factor on it): their common factor is unobservable. Groups with
    a null-space coupling between them (P_ik != 0) share the factor and are read out together. The
    Heavy's B gives {1, 2, 3, 4} (horizontals, null vector (1, 1, 1, 1)) and {5, 6, 7, 8} (verticals,
    (1, -1, -1, 1)); Odin's one group of all four, where :func:`normalised` is the global ratio.
    """
    b = np.asarray(effectiveness, dtype=float)
    m = b.shape[1]
    _, singular, vt = np.linalg.svd(b)
    basis = vt[int(rank.rank_of_singular_values(singular)) :].T  # orthonormal columns spanning null(B)
    linked = np.abs(basis @ basis.T) > tol
    if not np.all(np.diag(linked)):
        return [np.arange(m)]
    count, label = connected_components(linked, directed=False)
    return [np.flatnonzero(label == g) for g in range(count)]


def _read_only(array: np.ndarray) -> np.ndarray:
    array.setflags(write=False)
    return array
