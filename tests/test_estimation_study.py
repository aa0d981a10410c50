"""benchmarks.estimation_study's scoring, on a hand-made run whose answers are known."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from benchmarks.estimation_study import metrics, onsets


def hand_made_run() -> pd.DataFrame:
    """4 thrusters, 0-30 s: 1 dead to 10 s, then 3 at 50 % (Sec. 5's faults); w_hat 0.02 below truth."""
    t = np.round(np.arange(0.0, 30.0, 0.01), 2)
    weights = np.where(t[:, None] < 10.0, [0.0, 1.0, 1.0, 1.0], [1.0, 0.75, 0.5, 1.0])
    frame = pd.DataFrame({"t": t, "e_pos": np.full(t.size, 0.01)})
    for i in range(4):
        frame[f"thrust_{i + 1}"] = 0.5 if i else -0.4
        frame[f"weight_{i + 1}"] = weights[:, i]
        frame[f"w_hat_{i + 1}"] = np.clip(weights[:, i] - 0.02, 0.0, 1.0)
    frame.attrs.update(
        thrusters=4,
        bounds=([-0.8] * 4, [1.0] * 4),
        detections=[
            {"thruster": 1, "time": 0.9, "weight": 0.1},  # the dead one, 0.9 s late
            {"thruster": 4, "time": 12.0, "weight": 0.6},  # healthy: a false alarm
            {"thruster": 3, "time": 11.2, "weight": 0.6},  # the 50 % one, 1.2 s late
        ],
    )
    return frame


def test_onsets_are_the_losses_crossing_the_detection_threshold_including_one_from_the_start():
    assert onsets(hand_made_run()) == [(0, 0.0), (2, 10.0)]  # the 25 % loss of thruster 2 is below 0.3


def test_a_run_is_scored_per_onset_with_its_false_alarms():
    scores = metrics(hand_made_run())
    assert math.isclose(scores["delay_T1@0s"], 0.9) and math.isclose(scores["delay_T3@10s"], 1.2)
    assert scores["false_alarms"] == 1
    assert math.isclose(scores["error_end"], 0.02) and math.isclose(scores["error_settled"], 0.02)
    assert math.isclose(scores["peak_utilisation"], 0.5)  # -0.4 of a -0.8 bound, 0.5 of 1
    assert math.isclose(scores["rms_position"], 0.01)
