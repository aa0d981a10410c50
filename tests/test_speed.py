"""benchmarks.speed: what its tables count and how their columns relate (no wall-clock thresholds)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from benchmarks import speed
from benchmarks.speed import allocator_speed, batch_speed, odin_demands

WEIGHTS = np.array([1.0, 0.75, 0.5, 1.0])


class Counting:
    """An allocator that counts the calls and rows it is asked for, then delegates."""

    def __init__(self, inner):
        self.inner, self.calls, self.rows = inner, 0, 0

    def __getattr__(self, name):
        return getattr(self.inner, name)

    def allocate(self, demand, weights=None):
        self.calls += 1
        return self.inner.allocate(demand, weights)

    def allocate_many(self, demands, weights=None):
        self.calls += 1
        self.rows += len(demands)
        return self.inner.allocate_many(demands, weights)


@pytest.fixture
def counted(monkeypatch):
    """label -> the Counting allocators speed.build made for it, in order."""
    made: dict[str, list[Counting]] = {}
    build = speed.build

    def counting_build(label, effectiveness=None):
        allocator = Counting(build(label, effectiveness))
        made.setdefault(label, []).append(allocator)
        return allocator

    monkeypatch.setattr(speed, "build", counting_build)
    return made


def test_allocator_speed_times_every_demand_repeat_times_and_reports_accuracy_against_linf(counted):
    demands = odin_demands(20, WEIGHTS)
    frame = allocator_speed(["linf-cvxpy", "qp"], demands, WEIGHTS, repeat=3)
    assert list(frame.index) == ["linf", "linf-cvxpy", "qp"]
    # one reference linf (one batch of all demands), then one allocator per label, 3 x 20 timed calls each
    assert [(a.calls, a.rows) for a in counted["linf"]] == [(1, 20), (60, 0)]
    assert [(a.calls, a.rows) for a in counted["qp"]] == [(60, 0)]
    assert frame.loc["linf-cvxpy", "max_error"] < 1e-9 and frame.loc["linf-cvxpy", "linf_gap"] < 1e-7
    assert frame.loc["qp", "linf_gap"] > 1e-2  # the 2-norm optimum is not the l-inf one


class Clock:
    """A fake perf_counter that only the stub allocators below advance."""

    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


class Stub:
    """An allocator whose every ``allocate`` costs ``cost`` seconds of the fake clock (``solve`` of them
    inside its own solve_time) and answers the demand exactly with thrust ``level``."""

    def __init__(self, clock: Clock, cost: float, solve: float, level: float) -> None:
        self.clock, self.cost, self.solve, self.level = clock, cost, solve, level
        self.thrusters = 4

    def allocate(self, demand, weights=None):
        self.clock.now += self.cost
        return SimpleNamespace(
            solve_time=self.solve, achieved=np.asarray(demand), thrust=np.full(4, self.level)
        )

    def allocate_many(self, demands, weights=None):
        rows = len(demands)
        return SimpleNamespace(thrust=np.full((rows, 4), 0.5), feasible=np.ones(rows, dtype=bool))


def test_allocator_speed_times_exactly_the_allocate_call(monkeypatch):
    """With a clock only the allocators move, the table shows their costs and ratios, not the loop's."""
    clock = Clock()
    stubs = {"linf": (2e-6, 1e-6, 0.5), "slow": (5e-4, 4e-4, 0.7)}
    monkeypatch.setattr(speed.time, "perf_counter", clock)
    monkeypatch.setattr(speed, "build", lambda label, effectiveness=None: Stub(clock, *stubs[label]))
    frame = allocator_speed(["slow"], odin_demands(10, WEIGHTS), WEIGHTS, repeat=2)
    assert frame.loc["linf", "median_us"] == pytest.approx(2.0) and frame.loc[
        "slow", "median_us"
    ] == pytest.approx(500.0)
    assert frame.loc["slow", "ratio_to_linf"] == pytest.approx(250.0)
    assert frame.loc["slow", "solve_us"] == pytest.approx(400.0)
    assert frame.loc["slow", "linf_gap"] == pytest.approx(0.2) and frame.loc["linf", "linf_gap"] == 0.0


def test_batch_speed_warms_up_then_times_repeat_batches_of_every_row(counted):
    demands = odin_demands(1000, WEIGHTS)
    frame = batch_speed(["linf"], demands, WEIGHTS, repeat=2)
    (allocator,) = counted["linf"]
    assert (allocator.calls, allocator.rows) == (3, 10 + 2 * 1000)  # a 10-row warm-up, then 2 full batches
    assert frame.loc["linf", "rows"] == 1000


def test_core_speed_has_one_row_per_layout_and_the_readme_table_every_measure():
    core = speed.core_speed(calls=50, checked=10, cvxpy_calls=3, rows=(100, 1000))
    assert list(core.index) == ["odin", "vectored-eight", "bluerov2-heavy", "generic-6x8"]
    assert {"per_s_1e+02", "per_s_1e+03", "peak_MB", "allocate_speedup"} <= set(core.columns)
    table = speed.core_markdown(core).splitlines()
    assert len(table) == 2 + 1 + 4 + 2 + 1  # header, rule, tables, 4 per-call rows, 2 batch sizes, memory
    assert table[2].split("|")[2].strip() == "6 / 1"  # Odin: 6 planes (12 facets), no nested level
    assert all(line.count("|") == 6 for line in table)


def test_large_layouts_are_measured_with_their_exactness_against_highs():
    large = speed.large_layout_speed(calls=6, cvxpy_calls=2)
    assert list(large.index) == ["vectored-6dof-90deg", "random-6x24"]
    assert (large["max_t_gap"] < 1e-9).all()


def test_the_target_table_has_one_row_per_target_of_issue_15():
    core = speed.core_speed(calls=20, checked=5, cvxpy_calls=2, rows=(10**6,)).iloc[[0, 1, 3, 2]]
    weights = speed.weights_speed(fresh=5, cvxpy_calls=2, rows=100)
    large = pd.DataFrame({"allocate_speedup": [60.0, 55.0], "max_t_gap": [1e-15, 2e-15]}, index=["a", "b"])
    compiled = speed.compiled_speed(calls=20)
    helix = {"true_s": 1.0, "estimated_s": 1.1, "ratio": 1.1}
    table = speed.targets_markdown(core, weights, large, compiled, helix).splitlines()
    measures = [line.split("|")[1].strip() for line in table[2:]]
    assert [m.split(",")[0].split(" vs")[0] for m in measures] == [
        "fresh-weights `prepare` on the Heavy",
        "`allocate()`",
        "`allocate()` on a / b",
        "`plan.thrust`",
        "`allocate_many` at N = 1e6",
        "`allocate_many` with per-row weights",
        "60 s Heavy helix",
        "peak extra memory at N = 1e6 [MB]",
    ]
    assert "1.10x" in table[8] and "60x (t* gap 1e-15)" in table[4]


def test_the_printed_conditions_name_the_load_the_cpus_and_the_batch_threads(monkeypatch):
    monkeypatch.setattr(speed.os, "getloadavg", lambda: (16.0, 15.25, 14.0))
    line = speed.conditions()
    assert line.startswith("load average (1 / 5 / 15 min) 16.0 / 15.2 / 14.0; CPUs ")
    assert "; batch threads " in line
