"""Fault detection with isolation: a thruster is declared faulty only if its column explains the residual.

``estimation.faults`` declares thruster i faulty when its estimated loss 1 - w_hat_i stays above a
threshold. Two things make that test raise false alarms (issue 18): at start-up, the observer and the
RLS settle while the vehicle accelerates hard, and the transient reads as a loss; when one thruster dies,
the RLS spreads the new residual over every thruster whose regressor is correlated with the dead one's
before the data separate them, and a healthy neighbour crosses the threshold.

This detector adds two conditions to the same hysteresis test (Gertler 1998, *Fault Detection and
Diagnosis in Engineering Systems*, structured residuals: isolate by which fault direction the residual
lies along):

* **Isolation.** With the RLS innovation e_k = y_k - Phi_k theta_{k-1} (``estimation.faults``'
  normalised regression r = Phi w), the single-fault hypothesis "only thruster i has changed, by
  delta_i" explains the energy E_i = (sum_k mu^(K-k) Phi_i,k^T e_k)^2 / sum_k mu^(K-k) |Phi_i,k|^2 of
  the recent innovations (least squares on column i alone, exponentially weighted with time constant
  ``window``). Thruster i's hold counter advances only while E_i >= ``share`` max_j E_j: the residual
  must point along its own column. A healthy thruster dragged down by the RLS after another's fault
  explains less of the residual than the dead one and does not advance. With null-space excitation
  (``allocators.excitation``) the columns differ in time as well as direction, which is what lets
  E tell apart thrusters whose columns of B are alike.
* **Start-up.** No alarm is raised before ``warmup`` s: the observer's filter L(s) = K_O / (s + K_O)
  and the state observer settle in a few 1 / K_O (a choice: 3 / K_O = 1.5 s at K_O = 2 /s).

:meth:`IsolatingDetector.explained_share` gives E_i as a share of the recent innovation energy
sum_k mu^(K-k) |e_k|^2 (at most 1, by Cauchy-Schwarz): 1 when column i alone explains the residual, about
1 / k' for a persistent residual of random direction in the k' DOFs (``closedloop.fault_knowledge``
restarts its RLS only above that).

Raise, hold and clear otherwise follow ``estimation.faults`` (``FaultEstimatorSettings``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from estimation.faults import Detection, FaultEstimatorSettings


@dataclass(frozen=True)
class IsolationSettings:
    """Configuration of :class:`IsolatingDetector` (times in s).

    Attributes
    ----------
    window : float
        The time constant of the innovations' exponential weighting in E_i.
    share : float
        Thruster i may advance its hold counter only while E_i >= share * max_j E_j, in (0, 1].
    warmup : float
        No alarm is raised before this time.
    """

    window: float = 1.0
    share: float = 0.5
    warmup: float = 1.5

    def __post_init__(self) -> None:
        if not (np.isfinite(self.window) and self.window > 0.0):
            raise ValueError(f"IsolationSettings.window must be positive, got {self.window!r}")
        if not 0.0 < self.share <= 1.0:
            raise ValueError(f"IsolationSettings.share must lie in (0, 1], got {self.share!r}")
        if not (np.isfinite(self.warmup) and self.warmup >= 0.0):
            raise ValueError(f"IsolationSettings.warmup must be finite and >= 0, got {self.warmup!r}")


class IsolatingDetector:
    """The hysteresis test of ``estimation.faults`` gated by isolation and a start-up time (module docstring).

    Parameters
    ----------
    thrusters : int
        m.
    estimator : FaultEstimatorSettings
        dt, detect_loss, clear_loss, hold and min_confidence.
    settings : IsolationSettings
    """

    def __init__(
        self, thrusters: int, estimator: FaultEstimatorSettings, settings: IsolationSettings
    ) -> None:
        self.estimator = estimator
        self.settings = settings
        self._forget = float(np.exp(-estimator.dt / settings.window))
        self._hold = round(estimator.hold / estimator.dt)
        self._projection = np.zeros(thrusters)
        self._energy = np.zeros(thrusters)
        self._innovation = 0.0
        self._above = np.zeros(thrusters, dtype=int)
        self._alarms = np.zeros(thrusters, dtype=bool)
        self.detections: tuple[Detection, ...] = ()

    @property
    def alarms(self) -> np.ndarray:
        """Thrusters currently declared faulty (m,) bool."""
        return self._alarms.copy()

    def explained(self) -> np.ndarray:
        """E_i (m,): the recent innovation energy each single-thruster hypothesis explains."""
        return np.where(self._energy > 0.0, self._projection**2 / np.maximum(self._energy, 1e-300), 0.0)

    def explained_share(self) -> np.ndarray:
        """E_i / sum_k mu^(K-k) |e_k|^2 (m,) in [0, 1]: the share of the recent innovation energy that the
        single-fault hypothesis of thruster i explains (0 before any innovation)."""
        if self._innovation <= 0.0:
            return np.zeros_like(self._energy)
        return np.minimum(self.explained() / self._innovation, 1.0)

    def update(
        self,
        time: float,
        weights: np.ndarray,
        confidence: np.ndarray,
        innovation: np.ndarray,
        regressor: np.ndarray,
    ) -> np.ndarray:
        """One step's w_hat, confidence, innovation e (k',) and regressor Phi (k', m); the alarms."""
        self._projection = self._forget * self._projection + regressor.T @ innovation
        self._energy = self._forget * self._energy + np.sum(regressor**2, axis=0)
        self._innovation = self._forget * self._innovation + float(innovation @ innovation)
        explained = self.explained()
        isolated = explained >= self.settings.share * explained.max(initial=0.0)
        s = self.estimator
        loss = 1.0 - np.asarray(weights, dtype=float)
        excited = np.asarray(confidence) >= s.min_confidence
        over = excited & (loss > s.detect_loss)
        self._above = np.where(over, self._above + (isolated & over), 0)
        raised = ~self._alarms & (self._above > self._hold) & (time >= self.settings.warmup)
        cleared = self._alarms & excited & (loss < s.clear_loss)
        self.detections += tuple(
            Detection(int(i), float(time), float(weights[i])) for i in np.flatnonzero(raised)
        )
        self._alarms = (self._alarms | raised) & ~cleared
        return self.alarms
