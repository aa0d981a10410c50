"""The benchmark runner: its records, its survival of failures, resumption, process pool and Dask."""

from __future__ import annotations

import re
import sys
import threading
import time

import numpy as np
import pandas as pd
import pytest

import allocators
from benchmarks import runner
from benchmarks.cases import ODIN, Case, CaseSet, build_cases
from tests.damage import change_a_digit_in_csv

TINY = {"random_faults": 1, "random_demands": 3, "boundary": 2, "grid_points": 2}


@pytest.fixture(scope="module")
def cases() -> CaseSet:
    return build_cases(**TINY).select(["odin/healthy/*", "odin/table-*/*", "odin/dead-1/*"])


def comparable(frame: pd.DataFrame) -> pd.DataFrame:
    """Everything but the timing, which differs from run to run."""
    return frame.drop(columns=list(runner.TIMINGS)).reset_index(drop=True)


def test_records_every_quantity_of_the_table_1_case(cases):
    results = runner.run(
        cases.select(["odin/table-1/paper"]), ["linf", "truncate"], jobs=1, progress=False
    ).results
    linf, truncate = results.iloc[0], results.iloc[1]
    np.testing.assert_allclose(
        linf[[f"thrust_{j}" for j in range(1, 5)]].astype(float), [0.8267, 0.6933, 0.5333, -0.8267], atol=5e-5
    )
    assert linf["attainable"] and linf["feasible"] and linf["status"] == "optimal" and linf["error"] == ""
    assert linf["magnitude_error"] < 1e-12 and linf["direction_error_deg"] < 1e-6
    assert linf["thrust_linf"] == pytest.approx(0.826667, abs=1e-6)
    assert linf["bound_violation"] == 0.0 and linf["solve_time"] > 0.0
    # Table 1, truncation: achieved [0.38 0.32 0.24] against the demand [0.41 0.35 0.27]
    np.testing.assert_allclose(
        truncate[["achieved_1", "achieved_2", "achieved_3"]].astype(float), [0.38, 0.32, 0.24], atol=5e-5
    )
    miss = np.linalg.norm([0.03, 0.03, 0.03]) / np.linalg.norm([0.41, 0.35, 0.27])
    assert truncate["magnitude_error"] == pytest.approx(miss, rel=1e-3)
    assert truncate["residual"] == pytest.approx(0.03, abs=5e-5)
    assert truncate["direction_error_deg"] > 0.1
    assert not truncate["feasible"] and truncate["status"] == "truncated"
    assert truncate["thrust_l2"] == pytest.approx(np.linalg.norm([0.24, 0.4, 0.24, -1.0]), abs=1e-4)


def test_an_allocator_that_cannot_be_built_is_recorded_and_the_others_still_run(cases):
    results = runner.run(cases, ["no-such-allocator", "linf"], jobs=1, progress=False).results
    bad, good = results[results["allocator"] == "no-such-allocator"], results[results["allocator"] == "linf"]
    assert len(bad) == len(good) == len(cases)
    assert bad["error"].str.startswith("UnknownAllocatorError: unknown allocator 'no-such-allocator'").all()
    assert bad[list(runner.TIMINGS)].isna().all().all() and not bad["feasible"].any()
    assert (good["error"] == "").all() and good[list(runner.TIMINGS)].notna().all().all()


class _Waits:
    """An allocator stand-in whose call waits 50 ms without using the CPU (as a call waiting for a core)."""

    def allocate(self, demand, weights):
        time.sleep(0.05)
        return "allocation"


class _Hands:
    """An allocator stand-in that hands 50 ms of CPU work to a thread of its own, as a threaded solver."""

    def allocate(self, demand, weights):
        def spin() -> None:
            end = time.thread_time() + 0.05
            while time.thread_time() < end:
                pass

        worker = threading.Thread(target=spin)
        worker.start()
        worker.join()
        return "allocation"


def test_cpu_time_leaves_out_a_wait_and_counts_a_solver_thread_and_wall_time_counts_both():
    case = Case("odin/healthy/ok", "odin", "healthy", "grid", (0.1, 0.1, 0.1), (1.0,) * 4, 0.2)
    _, cpu, wall = runner.timed(_Waits(), case)
    assert wall >= 0.05 and cpu < 0.01
    _, cpu, wall = runner.timed(_Hands(), case)
    assert cpu >= 0.045 and wall >= 0.045


def test_every_row_that_ran_has_its_cpu_and_wall_time_and_cpu_never_exceeds_wall_for_linf(cases):
    results = runner.run(cases, ["linf", "truncate"], jobs=1, progress=False).results
    assert list(results.columns[: len(runner.COLUMNS)]) == list(runner.COLUMNS)
    assert set(runner.TIMINGS) <= set(results.columns)
    timings = results[list(runner.TIMINGS)]
    assert (timings > 0.0).all().all()
    # single-threaded methods: the call's CPU time fits inside its wall-clock span (clock resolution 1 ns)
    assert (results["cpu_time"] <= results["wall_time"] + 1e-6).all()
    # the allocator's own solve_time is a span inside the call
    assert (results["solve_time"] <= results["wall_time"] + 1e-6).all()


def test_a_failing_case_is_recorded_and_the_rest_of_its_chunk_still_runs():
    good = Case("odin/healthy/ok", "odin", "healthy", "grid", (0.1, 0.1, 0.1), (1.0,) * 4, 0.2)
    wrong = Case("odin/healthy/two-values", "odin", "healthy", "grid", (0.1, 0.1), (1.0,) * 4, 0.2)
    results = runner.run(CaseSet((ODIN,), (wrong, good)), ["linf"], jobs=1, progress=False).results
    assert results["error"].tolist()[0].startswith("ShapeError: demand must have shape (3,)")
    assert results["error"].tolist()[1] == "" and results["feasible"].tolist() == [False, True]


def test_resume_computes_only_the_missing_chunks_and_gives_the_same_results(cases, tmp_path, monkeypatch):
    names = ["linf", "scale"]
    first = runner.run(cases, names, jobs=1, progress=False, results_dir=tmp_path)
    chunk_files = sorted((tmp_path / "chunks").glob("*.csv"))
    assert len(chunk_files) == len(first.computed) == 2 * 4  # 2 allocators x 4 faults
    interrupted = chunk_files[3]
    interrupted.unlink()

    computed = []
    real_run_chunk = runner.run_chunk
    monkeypatch.setattr(
        runner, "run_chunk", lambda chunk: computed.append(chunk.key) or real_run_chunk(chunk)
    )
    second = runner.run(cases, names, jobs=1, progress=False, results_dir=tmp_path, resume=True)
    assert computed == [interrupted.stem] == list(second.computed)
    assert len(second.reused) == 7
    pd.testing.assert_frame_equal(comparable(second.results), comparable(first.results))


def test_resume_never_reuses_chunks_of_a_different_case_set(cases, tmp_path):
    runner.run(cases, ["linf"], jobs=1, progress=False, results_dir=tmp_path)
    reseeded = build_cases(seed=1, **TINY).select(["odin/healthy/*"])
    sweep = runner.run(reseeded, ["linf"], jobs=1, progress=False, results_dir=tmp_path, resume=True)
    assert sweep.reused == () and len(sweep.computed) == 1


def test_resume_without_a_results_directory_is_refused(cases):
    with pytest.raises(ValueError, match="results_dir"):
        runner.run(cases, ["linf"], jobs=1, progress=False, resume=True)


def test_process_pool_and_dask_cluster_give_the_results_of_a_serial_run(cases):
    distributed = pytest.importorskip("distributed")
    names = ["linf", "truncate"]
    serial = runner.run(cases, names, jobs=1, progress=False).results
    pooled = runner.run(cases, names, jobs=2, progress=False).results
    with distributed.LocalCluster(
        processes=False, n_workers=1, threads_per_worker=2, dashboard_address=None
    ) as cluster:
        on_dask = runner.run(cases, names, scheduler=cluster.scheduler_address, progress=False).results
    pd.testing.assert_frame_equal(comparable(pooled), comparable(serial))
    pd.testing.assert_frame_equal(comparable(on_dask), comparable(serial))


def test_a_dask_scheduler_without_dask_installed_says_how_to_install_it(cases, monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # makes `import distributed` fail
    with pytest.raises(allocators.SolverUnavailableError, match=r"pip install 'auv-allocation\[dask\]'"):
        runner.run(cases, ["linf"], scheduler="tcp://127.0.0.1:8786", progress=False)


def test_options_reach_the_allocator(cases):
    table_1 = cases.select(["odin/table-1/paper"])
    results = runner.run(
        table_1, ["truncate"], options={"truncate": {"saturation": "scale"}}, jobs=1, progress=False
    )
    row = results.results.iloc[0]
    assert row["status"] == "scaled"  # Table 1's scaling column: T = [0.2143 0.3571 0.2143 -1]
    assert row["thrust_2"] == pytest.approx(0.3571, abs=5e-5)


def test_resume_recomputes_a_chunk_whose_only_damage_is_one_changed_digit(cases, tmp_path):
    first = runner.run(cases, ["linf"], jobs=1, progress=False, results_dir=tmp_path)
    changed = sorted((tmp_path / "chunks").glob("*.csv"))[0]
    before = pd.read_csv(changed)
    change_a_digit_in_csv(changed, "thrust_1")
    after = pd.read_csv(changed)  # well-formed still: same rows and columns, one number differs
    assert after.shape == before.shape and before.compare(after).shape == (1, 2)  # thrust_1 of one row
    with pytest.warns(runner.ResumeWarning, match=f"{re.escape(str(changed))} does not match its checksum"):
        second = runner.run(cases, ["linf"], jobs=1, progress=False, results_dir=tmp_path, resume=True)
    assert second.rejected == (str(changed),) and list(second.computed) == [changed.stem]
    pd.testing.assert_frame_equal(comparable(second.results), comparable(first.results))
