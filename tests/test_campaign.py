"""Campaigns (benchmarks.campaign): the grid, resumption, the distributions and the CLI."""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pandas as pd
import pytest

from auv_alloc.cli import main
from benchmarks import campaign
from benchmarks.runner import ResumeWarning
from tests.damage import change_a_digit_in_json


def test_the_grid_adds_one_blind_run_per_cell_and_ideal_gets_one_seed():
    runs = campaign.grid(conditions=("ideal", "lab-tank"), seeds=3, thrusts=(80.0, 200.0))
    assert len(runs) == (1 + 3) * 2 * 3  # (ideal's one seed + 3) x 2 T_m x (none, true, estimated)
    assert len({run.key for run in runs}) == len(runs)
    blind = [run for run in runs if run.fault_knowledge == "none"]
    assert {run.allocator for run in blind} == {campaign.BLIND_ALLOCATOR} and len(blind) == 8
    assert {run.seed for run in runs if run.conditions == "ideal"} == {0}
    assert len(campaign.default_grid()) == 144 and len(campaign.quick_grid()) == 18
    # under ideal conditions only the seeded allocator (hybrid's QPSO) keeps its seeds
    seeded = campaign.grid(conditions=("ideal",), seeds=3, thrusts=(80.0,), allocators=("linf", "hybrid"))
    seeds = {(r.allocator, r.fault_knowledge): [] for r in seeded}
    for r in seeded:
        seeds[r.allocator, r.fault_knowledge].append(r.seed)
    assert seeds == {
        ("pinv", "none"): [0],
        **{("linf", k): [0] for k in ("true", "estimated")},
        **{("hybrid", k): [0, 1, 2] for k in ("true", "estimated")},
    }
    with pytest.raises(ValueError, match="'none' runs are added"):
        campaign.grid(knowledge=("none",))
    with pytest.raises(KeyError, match="valid presets"):
        campaign.grid(conditions=("space",))


def test_a_campaign_resumes_from_its_run_files(tmp_path):
    runs = campaign.grid(conditions=("ideal",), thrusts=(80.0,), knowledge=("true",), duration=1.0)
    first = campaign.run_campaign(runs, tmp_path, jobs=1)
    assert (first.computed, first.reused) == (2, 0)
    files = sorted((tmp_path / "runs").glob("*.json"))
    assert len(files) == 2
    record = json.loads(files[0].read_text())
    assert {"max_thrust", "seed", "conditions", "dt", "window", "rms_position_error"} <= set(record)
    again = campaign.run_campaign(runs, tmp_path, jobs=1)
    assert (again.computed, again.reused) == (0, 2)
    pd.testing.assert_frame_equal(first.results, again.results)


def test_a_run_record_whose_only_damage_is_one_changed_digit_is_named_and_recomputed(tmp_path):
    runs = campaign.grid(conditions=("ideal",), thrusts=(80.0,), knowledge=("true",), duration=1.0)
    first = campaign.run_campaign(runs, tmp_path, jobs=1)
    changed = sorted((tmp_path / "runs").glob("*.json"))[0]
    before = json.loads(changed.read_text())
    change_a_digit_in_json(changed, "rms_position_error")
    after = json.loads(changed.read_text())  # a valid record of the same run, one number differs
    assert [key for key in before if json.dumps(before[key]) != json.dumps(after[key])] == [
        "rms_position_error"
    ]
    with pytest.warns(ResumeWarning, match=f"{re.escape(str(changed))} does not match its checksum"):
        again = campaign.run_campaign(runs, tmp_path, jobs=1)
    assert (again.computed, again.reused) == (1, 1)
    pd.testing.assert_frame_equal(
        again.results.drop(columns="wall_time"), first.results.drop(columns="wall_time")
    )


def _results() -> pd.DataFrame:
    rows = []
    for seed in range(4):
        for thrust, blind in ((40.0, 1.0), (80.0, 100.0), (400.0, 3.0)):
            cell = {
                "scenario": "circle",
                "conditions": "lab-tank",
                "seed": seed,
                "max_thrust": thrust,
                "dt": 0.01,
            }
            cell["window"] = 20.0
            rows.append({**cell, "allocator": "pinv", "fault_knowledge": "none", "rms_position_error": blind})
            rows.append(
                {**cell, "allocator": "linf", "fault_knowledge": "true", "rms_position_error": 1.0 + seed}
            )
    return pd.DataFrame(rows)


def test_ratios_and_where_the_claim_holds():
    table = campaign.ratios(_results())
    assert len(table) == 12
    np.testing.assert_allclose(table[table["max_thrust"] == 80.0]["ratio"], 100.0 / np.arange(1.0, 5.0))
    summary = campaign.summarise_ratios(table)
    at_80 = summary[summary["max_thrust"] == 80.0].iloc[0]
    assert at_80["median"] == pytest.approx(np.median(100.0 / np.arange(1.0, 5.0)))
    assert at_80["p5"] < at_80["median"] < at_80["p95"] and at_80["n"] == 4
    where = campaign.holds(summary, threshold=5.0).iloc[0]
    assert (where["lowest"], where["highest"], where["thrusts"]) == (80.0, 80.0, "80")


def test_detection_delay_false_alarms_and_weight_error_of_a_hand_made_run():
    t = np.arange(0.0, 4.0, 0.5)
    weight_1 = np.where(t < 1.0, 1.0, 0.0)
    frame = pd.DataFrame(
        {
            "t": t,
            "e_pos": np.full(t.size, 0.01),
            "e_psi": np.zeros(t.size),
            "feasible": True,
            "solve_time": 1e-5,
            **{f"demand_{a}": 0.0 for a in "XYN"},
            **{f"applied_{a}": 0.0 for a in "XYN"},
            "thrust_1": 0.5,
            "thrust_2": 0.5,
            "weight_1": weight_1,
            "weight_2": 1.0,
            "w_hat_1": np.where(t < 2.0, 1.0, 0.1),
            "w_hat_2": 1.0,
        }
    )
    frame.attrs.update(
        dt=0.5,
        detections=[{"thruster": 1, "time": 2.5, "weight": 0.1}, {"thruster": 2, "time": 3.0, "weight": 0.6}],
    )
    found = campaign.run_figures(frame, window=2.0)
    assert found["detection_delay"] == pytest.approx(1.5)
    assert (found["missed_faults"], found["false_alarms"]) == (0.0, 1.0)
    assert found["weight_error"] == pytest.approx(0.1)
    assert math.isnan(campaign.run_figures(frame.drop(columns=["w_hat_1", "w_hat_2"]))["detection_delay"])


def test_cli_campaign_writes_tables_and_says_what_it_did(tmp_path, capsys):
    out = tmp_path / "campaign"
    argv = ["campaign", "--out", str(out), "--conditions", "ideal", "--thrusts", "80", "--duration", "1"]
    assert main([*argv, "--knowledge", "true", "--jobs", "1", "--no-plots"]) == 0
    printed = capsys.readouterr().out
    assert "No-FA / FA RMS position error" in printed and "2 runs, 2 computed, 0 reused" in printed
    for name in ("results.csv", "summary.csv", "ratios.csv", "ratio_summary.csv", "summary.md"):
        assert (out / name).exists()
    assert main([*argv, "--knowledge", "true", "--jobs", "1", "--no-plots"]) == 0
    assert "2 runs, 0 computed, 2 reused" in capsys.readouterr().out
    assert main(["campaign", "--out", str(out), "--allocators", "nope"]) != 0


def test_cli_campaign_quick_draws_the_ratio_curve_and_the_box_plots(tmp_path, capsys):
    out = tmp_path / "quick"
    assert main(["campaign", "--quick", "--out", str(out)]) == 0
    assert "18 runs, 18 computed, 0 reused" in capsys.readouterr().out
    for name in ("ratio_vs_thrust.png", "rms_by_allocator.png"):
        assert (out / "plots" / name).stat().st_size > 10_000
    assert len(list((out / "runs").glob("*.json"))) == 18


def test_a_campaign_on_a_real_dask_cluster_gives_the_process_pool_s_results(tmp_path):
    """A `dask scheduler` and two `dask worker` processes started here (killed after): the same rows."""
    import os
    import signal
    import socket
    import subprocess
    import sys
    from pathlib import Path

    pytest.importorskip("distributed")
    runs = campaign.grid(conditions=("ideal", "lab-tank"), seeds=1, thrusts=(80.0,), duration=1.0)
    pooled = campaign.run_campaign(runs, tmp_path / "pool", jobs=2).results
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    address = f"tcp://127.0.0.1:{port}"
    root = Path(__file__).resolve().parents[1]
    env = {**os.environ, "PYTHONPATH": f"{root}{os.pathsep}{os.environ.get('PYTHONPATH', '')}"}
    scheduler = [sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1"]
    worker = [sys.executable, "-m", "distributed.cli.dask_worker", address, "--nworkers", "1"]
    started = [
        subprocess.Popen(
            [*scheduler, "--port", str(port), "--dashboard-address", ":0"],
            env=env, cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            start_new_session=True,
        )
    ]  # fmt: skip
    try:
        started += [
            subprocess.Popen(
                [*worker, "--nthreads", "1", "--no-dashboard"],
                env=env, cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                start_new_session=True,
            )
            for _ in range(2)
        ]  # fmt: skip
        from distributed import Client

        with Client(address, timeout=60) as client:
            client.wait_for_workers(2, timeout=60)
        on_dask = campaign.run_campaign(runs, tmp_path / "dask", scheduler=address)
        assert (on_dask.computed, on_dask.reused) == (len(runs), 0)
    finally:
        for process in reversed(started):
            os.killpg(process.pid, signal.SIGTERM)
        for process in started:
            try:
                process.wait(timeout=20)
            except subprocess.TimeoutExpired:
                os.killpg(process.pid, signal.SIGKILL)
                process.wait()
    measured = ["wall_time"]
    pd.testing.assert_frame_equal(on_dask.results.drop(columns=measured), pooled.drop(columns=measured))


# -- the BlueROV2 Heavy's grid ----------------------------------------------------------------------------


def test_the_heavy_grid_is_every_scenario_preset_knowledge_allocator_and_seed():
    runs = campaign.heavy_grid(seeds=5)
    # lab-tank and harbour: every seed; ideal (no noise, no current): hybrid's QPSO every seed, the rest one
    assert len(runs) == 4 * 3 * (2 * 4 * 5 + (3 + 5)) and len({run.key for run in runs}) == len(runs)
    ideal = [run for run in runs if run.conditions == "ideal"]
    assert {run.seed for run in ideal if run.allocator == "hybrid"} == set(range(5))
    assert {run.seed for run in ideal if run.allocator != "hybrid"} == {0}
    assert {run.scenario for run in runs} == {"helix", "helix-fast", "lawnmower", "station-keeping"}
    assert {run.conditions for run in runs} == {"ideal", "lab-tank", "harbour"}
    assert {run.fault_knowledge for run in runs} == {"true", "estimated", "none"}
    assert {run.allocator for run in runs} == {"linf", "qp", "hybrid", "pinv"}
    assert {run.max_thrust for run in runs} == {None}  # the T200s of the vehicle itself
    assert len(campaign.heavy_quick_grid()) == 36
    with pytest.raises(ValueError, match="not the BlueROV2 Heavy's"):
        campaign.heavy_grid(("circle",))


def test_a_heavy_campaign_summarises_medians_and_bands_per_cell(tmp_path):
    runs = campaign.heavy_grid(
        ("station-keeping",), ("ideal", "harbour"), ("true",), ("linf",), seeds=2, duration=1.0
    )
    done = campaign.run_campaign(runs, tmp_path, jobs=1)
    assert done.computed == 3 and campaign.is_heavy(done.results)  # ideal linf: one seed
    table = campaign.heavy_summary(done.results)
    assert list(table["conditions"]) == ["ideal", "harbour"] and list(table["n"]) == [1, 2]
    harbour = done.results[done.results["conditions"] == "harbour"]
    row = table[table["conditions"] == "harbour"].iloc[0]
    max_cm = 100.0 * harbour["max_position_error"]
    assert row["max position [cm] median"] == pytest.approx(max_cm.median())
    assert row["max position [cm] p5"] == pytest.approx(np.quantile(max_cm, 0.05))
    assert row["max position [cm] p95"] == pytest.approx(np.quantile(max_cm, 0.95))
    assert 0.0 <= row["at a bound [% steps] median"] <= 100.0
    assert math.isfinite(row["max roll [deg] median"]) and math.isfinite(row["peak abs(T) median"])
    written = campaign.write_campaign(done, tmp_path)
    assert [path.name for path in written] == ["results.csv", "summary.csv", "summary.md"]
    assert "BlueROV2 Heavy" in (tmp_path / "summary.md").read_text()
