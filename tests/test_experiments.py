"""auv_alloc.experiments: which runs each figure needs, the files a scenario and the whole paper write."""

from __future__ import annotations

import math
import re

import numpy as np
import pandas as pd
import pytest

import allocators
from auv_alloc import experiments
from auv_alloc import runs as loop_runs
from auv_alloc.experiments import figure_numbers, figure_runs
from auv_alloc.runs import RunSpec
from closedloop import metrics

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _plan(specs: tuple[RunSpec, ...]) -> list[tuple[str, str, bool]]:
    return [(spec.label, spec.allocator, spec.accommodating) for spec in specs]


# -- which runs ----------------------------------------------------------------------------------------


@pytest.mark.parametrize("scenario", ["circle", "sinusoid"])
def test_fault_figures_compare_the_papers_allocator_with_a_blind_pseudo_inverse(scenario):
    specs = figure_runs(scenario)
    assert _plan(specs) == [("with FA (hybrid)", "hybrid", True), ("without FA (pinv)", "pinv", False)]
    assert {spec.controller for spec in specs} == {"cascaded"} and {spec.scenario for spec in specs} == {
        scenario
    }


def test_compare_runs_linf_and_hybrid_with_accommodation_the_chosen_allocator_first():
    assert _plan(figure_runs("sinusoid", compare=True)) == [
        ("with FA (hybrid)", "hybrid", True),
        ("with FA (linf)", "linf", True),
        ("without FA (pinv)", "pinv", False),
    ]
    labels = [spec.label for spec in figure_runs("circle", allocator="qpso", compare=True)]
    assert labels == ["with FA (qpso)", "with FA (hybrid)", "with FA (linf)", "without FA (pinv)"]


def test_no_fa_keeps_the_blind_run_alone_through_the_chosen_allocator():
    assert _plan(figure_runs("circle", accommodated=False)) == [("without FA (pinv)", "pinv", False)]
    assert _plan(figure_runs("circle", allocator="linf", accommodated=False)) == [
        ("without FA (linf)", "linf", False)
    ]


def test_comparison_runs_the_four_controllers_or_the_one_asked_for():
    specs = figure_runs("comparison", duration=5.0)
    assert [spec.controller for spec in specs] == ["cascaded", "adaptive", "rbf-nn", "backstepping-smc"]
    assert [spec.label for spec in specs] == [spec.controller for spec in specs]
    assert {(spec.allocator, spec.duration) for spec in specs} == {("hybrid", 5.0)}
    assert [spec.controller for spec in figure_runs("comparison", controller="adaptive")] == ["adaptive"]


@pytest.mark.parametrize(
    ("kwargs", "error", "message"),
    [
        ({"scenario": "spiral"}, KeyError, "valid names: circle"),
        ({"scenario": "circle", "controller": "lqr"}, ValueError, "unknown controller 'lqr'"),
        ({"scenario": "circle", "allocator": "magic"}, allocators.UnknownAllocatorError, "'magic'"),
        ({"scenario": "circle", "duration": 0.0}, ValueError, "duration must be positive"),
        ({"scenario": "comparison", "accommodated": False}, ValueError, "has no fault"),
        ({"scenario": "comparison", "compare": True}, ValueError, "has no fault"),
    ],
)
def test_bad_requests_are_refused_before_anything_runs(kwargs, error, message):
    with pytest.raises(error, match=re.escape(message)):
        figure_runs(**kwargs)


# -- running and writing -------------------------------------------------------------------------------


def test_a_process_pool_gives_the_runs_one_process_gives():
    specs = figure_runs("circle", duration=0.5)
    alone, pooled = loop_runs.simulate_runs(specs, jobs=1), loop_runs.simulate_runs(specs, jobs=2)
    for one, other in zip(alone, pooled, strict=True):
        assert one.attrs["label"] == other.attrs["label"]
        measured = ["solve_time"]  # wall-clock, differs from run to run
        pd.testing.assert_frame_equal(one.drop(columns=measured), other.drop(columns=measured))


def test_write_scenario_writes_a_time_series_per_run_the_metrics_and_figs_9_to_11(tmp_path):
    specs = figure_runs("circle", allocator="linf", duration=1.0)
    runs = loop_runs.by_label(specs, loop_runs.simulate_runs(specs))
    written = experiments.write_scenario("circle", runs, tmp_path)
    assert [path.name for path in written] == [
        "with-fa-linf.csv",
        "without-fa-pinv.csv",
        "metrics.csv",
        "fig09_circle_tracking.png",
        "fig10_circle_errors.png",
        "fig11_circle_thrusts.png",
    ]
    series = pd.read_csv(tmp_path / "with-fa-linf.csv")
    assert list(series.columns) == list(runs["with FA (linf)"].columns) and len(series) == 100
    table = pd.read_csv(tmp_path / "metrics.csv")
    assert list(table.columns[:6]) == [
        "label",
        "scenario",
        "controller",
        "allocator",
        "fault_knowledge",
        "duration",
    ]
    assert list(table.columns[6:]) == list(metrics(runs["with FA (linf)"]))
    assert table["allocator"].tolist() == ["linf", "pinv"]
    assert table["fault_knowledge"].tolist() == ["true", "none"]
    np.testing.assert_allclose(table["duration"], 1.0)
    for path in written[3:]:
        assert path.read_bytes()[:8] == PNG_SIGNATURE


def _hand_made_run() -> pd.DataFrame:
    """12 steps of 1 s; thruster 1 dead for t <= 4 while commanded 0.3, then healthy."""
    t = np.arange(12) * 1.0
    frame = pd.DataFrame(
        {
            "t": t,
            "e_pos": [0.9, 0.5, 0.3, 0.2, 0.1, 0.08, 0.06, 0.04, 0.03, 0.02, 0.01, 0.005],
            "e_psi": np.zeros(12),
            "thrust_1": np.full(12, 0.3),
            "thrust_2": np.full(12, -0.7),
            "weight_1": np.r_[np.zeros(5), np.ones(7)],
            "weight_2": np.ones(12),
            "demand_X": np.ones(12),
            "applied_X": np.r_[np.zeros(5), np.ones(7)],
            **{f"{kind}_{axis}": np.zeros(12) for kind in ("demand", "applied") for axis in "YN"},
            "feasible": np.ones(12, dtype=bool),
            "solve_time": np.full(12, 1e-5),
        }
    )
    frame.attrs.update(dt=1.0, wall_time=0.25)
    return frame


def test_figure_numbers_on_a_hand_made_run():
    found = figure_numbers(_hand_made_run())
    assert found["max_error_after_5s"] == 0.08  # t = 5 included
    assert found["max_error_after_10s"] == 0.005  # t = 10 excluded: only t = 11
    assert found["dead_thrust"] == 0.3  # thruster 2 never dies, its -0.7 does not count
    assert found["unapplied_percent"] == pytest.approx(100.0 * 5 / 12)
    assert found["wall_time"] == 0.25 and found["time_to_band"] == 7.0


def test_figure_numbers_are_nan_where_a_run_is_too_short_or_nothing_is_dead():
    short = _hand_made_run().iloc[:5].assign(weight_1=1.0)
    found = figure_numbers(short)
    assert all(math.isnan(found[key]) for key in ("max_error_after_5s", "max_error_after_10s", "dead_thrust"))


# -- the whole paper, reduced ----------------------------------------------------------------------------


def test_the_index_links_only_files_the_reproduction_wrote(quick_reproduction):
    out, code, _ = quick_reproduction
    assert code == 0
    index = (out / "index.md").read_text()
    links = re.findall(r"\]\(([^)]+)\)", index)
    written = {path.relative_to(out).as_posix() for path in out.rglob("*") if path.is_file()}
    assert links and set(links) <= written
    figures = re.findall(r"!\[(fig\d\d)_", index)
    assert figures == [f"fig{n:02d}" for n in range(9, 16)]
    assert {"bench/plots/runtime.png", "bench/plots/error_vs_runtime.png"} <= set(links)


def test_the_index_puts_the_published_tables_next_to_ours(quick_reproduction):
    index = (quick_reproduction[0] / "index.md").read_text()
    table_1_linf = next(line for line in index.splitlines() if "| linf " in line and "| T " in line)
    assert table_1_linf.count("[0.8267 0.6933 0.5333 -0.8267]") == 2  # paper column, our column
    assert index.count("[0.3753 0.2815 0.1877]") == 2  # Table 2, scaling, tau_R


def test_each_scenarios_metrics_cover_every_run_of_its_figures(quick_reproduction):
    out = quick_reproduction[0] / "closedloop"
    expected = {
        "circle": ["with FA (hybrid)", "with FA (linf)", "without FA (pinv)"],
        "sinusoid": ["with FA (hybrid)", "with FA (linf)", "without FA (pinv)"],
        "comparison": ["cascaded", "adaptive", "rbf-nn", "backstepping-smc"],
    }
    for scenario, labels in expected.items():
        table = pd.read_csv(out / scenario / "metrics.csv")
        assert table["label"].tolist() == labels
        np.testing.assert_allclose(table["duration"], 3.0)  # --quick


def test_the_index_ends_with_the_bluerov2_heavy_study(quick_reproduction):
    out = quick_reproduction[0]
    index = (out / "index.md").read_text()
    heavy = index[index.index("## BlueROV2 Heavy in 6 DOF") :]
    assert "## Allocator benchmark" not in heavy  # the section comes last
    study = pd.read_csv(out / "bluerov2-heavy" / "study.csv")
    assert len(study) == 4 * 4 * 2  # scenarios x (linf, qp, hybrid, pinv) x (without, with the box)
    assert set(study["scenario"]) == {"helix", "lawnmower", "station-keeping", "helix-fast"}
    shared = study[study["note"].fillna("") != ""]
    assert set(zip(shared["allocator"], shared["rate_box"], strict=True)) == {("hybrid", True)}
    assert "![track_views](bluerov2-heavy/helix-fast/track_views.png)" in heavy
    healthy = pd.read_csv(out / "bluerov2-heavy" / "healthy.csv")
    assert healthy["controller"].tolist() == ["cascaded", "pid", "cascaded", "pid"]


def test_the_campaign_step_writes_its_summary_and_resumes_instead_of_rerunning(tmp_path, monkeypatch):
    from benchmarks import campaign

    tiny = campaign.heavy_grid(("helix",), ("ideal",), ("true",), ("linf", "pinv"), seeds=1, duration=1.0)
    monkeypatch.setattr(campaign, "heavy_quick_grid", lambda: tiny)
    first = experiments.reproduce_campaign(tmp_path / "campaign-heavy", jobs=1, quick=True)
    assert (first.computed, first.reused, len(first.results)) == (2, 0, 2)
    assert all(path.exists() for path in first.files)
    again = experiments.reproduce_campaign(tmp_path / "campaign-heavy", jobs=1, quick=True)
    assert (again.computed, again.reused) == (0, 2)
    pd.testing.assert_frame_equal(
        again.results.drop(columns=["wall_time"]), first.results.drop(columns=["wall_time"])
    )
    text = again.markdown(tmp_path)
    rows = [line for line in text.splitlines() if line.startswith("|") and "helix" in line]
    assert text.startswith("## BlueROV2 Heavy campaign") and len(rows) == 2  # one per allocator cell
    assert all("ideal" in row for row in rows)
    assert "campaign-heavy/summary.md" in text


def test_the_estimation_step_writes_the_study_s_table_and_figures_and_resumes(tmp_path):
    """--estimation --quick: Odin's circle and the Heavy's helix, estimated and identified+exc, 3 s."""
    first = experiments.reproduce_estimation(tmp_path / "estimation", jobs=1, quick=True)
    assert (first.computed, first.reused, len(first.results)) == (4, 0, 4)
    assert all(path.exists() for path in first.files)
    assert {p.name for p in first.files} >= {"summary.md", "weights_circle.png", "weights_helix.png"}
    again = experiments.reproduce_estimation(tmp_path / "estimation", jobs=1, quick=True, draw=False)
    assert (again.computed, again.reused) == (0, 4)
    text = again.markdown(tmp_path)
    rows = [line for line in text.splitlines() if line.startswith("| odin") or line.startswith("| bluerov2")]
    assert text.startswith("## Telling the thrusters apart") and len(rows) == 4
    assert "estimation/summary.md" in text and "RMS position from 5 s on" in text


def test_the_rate_box_sentence_says_leaves_when_the_error_did_not_change_at_three_digits():
    def row(allocator, knowledge, box, position):
        return {"scenario": "helix", "allocator": allocator, "fault_knowledge": knowledge, "rate_box": box,
                "max_position_cm": position, "max_roll_deg": 0.1, "max_pitch_deg": 0.1}  # fmt: skip

    same = pd.DataFrame([row("linf", "true", False, 0.06451), row("pinv", "none", False, 1.0),
                         row("linf", "true", True, 0.06449)])  # fmt: skip
    lines = experiments._study_observations(same)
    assert lines[1] == "helix: linf's max position error: the rate box leaves it at 0.0645 cm."
    moved = same.assign(max_position_cm=[0.0645, 1.0, 0.0712])
    assert experiments._study_observations(moved)[1].endswith("moves it from 0.0645 cm to 0.0712 cm.")
