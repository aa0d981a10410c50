"""Issue 18's study: its scoring on a hand-made run whose answers are known, its table, and its runs as a
resumable campaign."""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import asdict

import numpy as np
import pandas as pd
import pytest

from benchmarks import atomic, campaign
from benchmarks.estimation_study import CONFIGS, grid, main, summary


def hand_made_run() -> pd.DataFrame:
    """4 thrusters, 0-30 s: 1 dead to 10 s, then 2 at 75 % and 3 at 50 % (Sec. 5's faults); w_hat 0.02
    below the truth; thrust -0.4 on thruster 1 (of a -0.8 bound) and 0.5 on the others (of 1)."""
    t = np.round(np.arange(0.0, 30.0, 0.01), 2)
    weights = np.where(t[:, None] < 10.0, [0.0, 1.0, 1.0, 1.0], [1.0, 0.75, 0.5, 1.0])
    frame = pd.DataFrame(
        {
            "t": t,
            "e_pos": np.full(t.size, 0.01),
            "e_psi": np.zeros(t.size),
            "feasible": True,
            "solve_time": 1e-5,
            **{f"demand_{a}": 0.0 for a in "XYN"},
            **{f"applied_{a}": 0.0 for a in "XYN"},
        }
    )
    for i in range(4):
        frame[f"thrust_{i + 1}"] = 0.5 if i else -0.4
        frame[f"weight_{i + 1}"] = weights[:, i]
        frame[f"w_hat_{i + 1}"] = np.clip(weights[:, i] - 0.02, 0.0, 1.0)
    frame.attrs.update(
        dt=0.01,
        bounds=([-0.8] * 4, [1.0] * 4),
        detections=[
            {"thruster": 1, "time": 0.9, "weight": 0.1},  # the dead one, 0.9 s late
            {"thruster": 4, "time": 12.0, "weight": 0.6},  # healthy: a false alarm
            {"thruster": 3, "time": 11.2, "weight": 0.6},  # the 50 % one, 1.2 s late
            {"thruster": 1, "time": 15.0, "weight": 0.6},  # thruster 1, healthy again: a false alarm
        ],
    )
    return frame


def test_each_onset_is_scored_alone_and_a_detection_after_the_fault_ended_is_no_delay():
    assert campaign.onset_delays(hand_made_run()) == [
        {"thruster": 1, "onset": 0.0, "delay": pytest.approx(0.9)},  # from the start
        {"thruster": 3, "onset": 10.0, "delay": pytest.approx(1.2)},  # the 25 % loss of 2 is below 0.3
    ]


def test_a_run_is_scored_with_its_weight_errors_false_alarms_and_utilisation():
    scores = campaign.run_figures(hand_made_run())
    assert scores["false_alarms"] == 2 and scores["missed_faults"] == 0
    assert scores["detection_delay"] == pytest.approx((0.9 + 1.2) / 2)
    for phase in ("first_phase", "settled", "end"):  # 9.99 s, 20 s, 29.99 s: 0.02 below the truth
        assert scores[f"weight_error_{phase}"] == pytest.approx(0.02)
    assert scores["peak_utilisation"] == pytest.approx(0.5)  # -0.4 of a -0.8 bound, 0.5 of 1
    assert scores["rms_error_after_5s"] == pytest.approx(0.01)
    assert scores["excitation_level"] == 0.0


def _record(seed: int, config: str, delays: tuple[float | None, float | None]) -> dict[str, object]:
    knowledge, excited = CONFIGS[config]
    run = campaign.CampaignRun("circle", "lab-tank", seed, None, "linf", knowledge, 0.01, 30.0, excited)
    onsets = [
        {"thruster": 1, "onset": 0.0, "delay": delays[0]},
        {"thruster": 3, "onset": 10.0, "delay": delays[1]},
    ]
    numbers = dict.fromkeys(campaign.METRICS, 0.5)
    return {**asdict(run), **numbers, "run_duration": 30.0, "onsets": onsets, "detections": []}


def test_the_table_gives_each_onset_its_own_delays_over_seeds_and_counts_the_missed():
    results = pd.DataFrame(
        [
            _record(1, "identified+exc", (0.8, 2.0)),
            _record(2, "identified+exc", (1.0, None)),
            _record(1, "true", (None, None)),
        ]
    )
    table = summary(results).set_index("config")
    assert table.loc["identified+exc", "detection delay [s] per onset"] == (
        "T1 at 0 s: 0.9 [0.8, 1]; T3 at 10 s: 2 (1 of 2 missed)"
    )
    assert table.loc["identified+exc", "seeds"] == "1, 2" and table.loc["true", "seeds"] == "1"
    assert table.loc["true", "detection delay [s] per onset"] == ""  # told the weights: nothing to detect
    assert table.loc["true", "false alarms"] == "" and table.loc["true", "RMS position [cm]"] == "50"


def test_the_study_s_configs_are_campaign_runs_with_the_knowledge_and_excitation_they_name():
    runs = grid((1,), cases=("circle", "helix"), duration=30.5)
    assert len(runs) == 2 * len(CONFIGS)
    excited = {(r.scenario, r.fault_knowledge) for r in runs if r.excitation}
    assert excited == {
        ("circle", "identified"),
        ("circle", "true"),
        ("helix", "identified"),
        ("helix", "true"),
    }
    assert {r.duration for r in runs if r.scenario == "circle"} == {30.0}  # the circle's own 30 s
    with pytest.raises(ValueError, match="unknown config"):
        grid((1,), configs=("guessed",))


def test_a_run_without_excitation_keeps_the_name_and_record_it_had_before_the_field_existed(tmp_path):
    run = campaign.CampaignRun("circle", "lab-tank", 3, None, "linf", "estimated")
    before = {k: v for k, v in asdict(run).items() if k != "excitation"}  # the record as stored then
    digest = hashlib.sha1(repr(before).encode()).hexdigest()[:10]
    assert run.key.endswith(digest)
    path = atomic.write_text(
        tmp_path / "old.json", json.dumps({**before, "rms_position_error": 0.1}), checksum=True
    )
    assert campaign.read_record(path, run)["rms_position_error"] == 0.1
    excited = campaign.CampaignRun("circle", "lab-tank", 3, None, "linf", "estimated", excitation=True)
    assert excited.key != run.key
    with pytest.raises(campaign.CorruptResultError, match="does not hold the record"):
        campaign.read_record(path, excited)


def test_the_study_runs_as_a_campaign_that_resumes(tmp_path, capsys):
    argv = ["--seeds", "1", "--cases", "circle", "--configs", "estimated", "identified+exc"]
    argv += ["--duration", "2", "--jobs", "1", "--no-figures", "--out", str(tmp_path)]
    main(argv)
    assert "2 runs (2 computed, 0 reused)" in capsys.readouterr().out
    results = pd.read_csv(tmp_path / "results.csv")
    excited = results.set_index("excitation")
    assert excited.loc[True, "excitation_level"] > 0.0 and excited.loc[False, "excitation_level"] == 0.0
    assert math.isfinite(excited.loc[True, "weight_error_end"])
    table = pd.read_csv(tmp_path / "summary.csv")
    assert table[["vehicle", "config"]].values.tolist() == [["odin", "estimated"], ["odin", "identified+exc"]]
    assert "T1 at 0 s" in (tmp_path / "summary.md").read_text()  # the dead thruster's onset, scored
    main(argv)
    assert "2 runs (0 computed, 2 reused)" in capsys.readouterr().out
