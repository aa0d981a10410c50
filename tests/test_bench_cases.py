"""Benchmark case sets: reproducible, with the paper's faults, boundary demands exactly on ||T*||_inf = 1."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import linprog

import allocators
from allocators.exact import attainable
from benchmarks.cases import ODIN, Layout, build_cases
from tests.oracles import linprog_linf

SMALL = {"random_faults": 2, "random_demands": 4, "boundary": 3}


def test_same_seed_gives_same_ids_and_demands():
    first, second = build_cases(seed=7, **SMALL), build_cases(seed=7, **SMALL)
    assert first.cases == second.cases
    assert len(set(first.ids)) == len(first)


def test_another_seed_keeps_ids_but_draws_other_random_demands():
    first, other = build_cases(seed=1, **SMALL), build_cases(seed=2, **SMALL)
    assert first.ids == other.ids
    random_first = [c.demand for c in first.cases if c.kind == "random"]
    random_other = [c.demand for c in other.cases if c.kind == "random"]
    assert random_first != random_other
    grid = [c.demand for c in first.cases if c.kind == "grid"]
    assert grid == [c.demand for c in other.cases if c.kind == "grid"]


def test_a_case_does_not_depend_on_which_other_layouts_are_built():
    wide = Layout("wide", np.hstack([allocators.ODIN_EFFECTIVENESS, [[0.25], [0.0], [0.1]]]))
    alone = {c.id: c for c in build_cases((ODIN,), seed=3, **SMALL).cases}
    together = {c.id: c for c in build_cases((wide, ODIN), seed=3, **SMALL).cases}
    assert all(together[case_id] == case for case_id, case in alone.items())


def test_fault_patterns_cover_healthy_each_dead_thruster_and_the_papers_partial_faults():
    cases = build_cases(**SMALL)
    weights = {c.fault: c.weights for c in cases.cases}
    assert weights["healthy"] == (1.0, 1.0, 1.0, 1.0)
    for i in range(4):
        assert weights[f"dead-{i + 1}"] == tuple(0.0 if j == i else 1.0 for j in range(4))
    assert weights["table-1"] == (0.5, 1.0, 1.0, 1.0)
    assert weights["table-2"] == (1.0, 0.75, 0.5, 1.0)
    partial = [w for name, w in weights.items() if name.startswith("partial-")]
    assert len(partial) == 2 and all(0.25 <= x <= 1.0 for w in partial for x in w)


def test_paper_demands_sit_under_the_papers_faults_with_the_papers_linf_norms():
    cases = {c.id: c for c in build_cases(**SMALL).cases}
    table_1, table_2 = cases["odin/table-1/paper"], cases["odin/table-2/paper"]
    assert table_1.demand == (0.41, 0.35, 0.27)
    assert table_2.demand == (0.4, 0.3, 0.2)
    assert table_1.linf_optimum == pytest.approx(0.826667, abs=1e-6)  # Table 1's QPSO norm
    assert table_2.linf_optimum == pytest.approx(0.8, abs=1e-12)  # Table 2's QPSO norm
    assert table_1.attainable and table_2.attainable


def test_boundary_demands_have_linf_optimum_one_and_beyond_demands_1_2_by_an_independent_lp():
    cases = build_cases(**SMALL)
    checked = 0
    for case in cases.cases:
        if case.kind in ("boundary", "beyond"):
            expected = 1.0 if case.kind == "boundary" else 1.2
            oracle = linprog_linf(ODIN.effectiveness, case.weights, case.demand)
            assert oracle == pytest.approx(expected, abs=1e-8), case.id
            assert case.attainable == (case.kind == "boundary")
            checked += 1
    assert checked == 2 * 3 * len({c.fault for c in cases.cases})


def test_linf_optimum_matches_the_lp_on_grid_and_random_demands():
    for case in build_cases(**SMALL).cases[::7]:
        oracle = linprog_linf(ODIN.effectiveness, case.weights, case.demand)
        assert case.linf_optimum == pytest.approx(oracle, abs=1e-9), case.id


def test_demand_outside_the_range_of_a_rank_deficient_fault_is_unattainable():
    effectiveness = np.array([[1.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    zonotope = attainable(effectiveness, np.array([1.0, 1.0, 0.0]))
    assert math.isinf(zonotope.gauge(np.array([0.0, 0.5])))
    assert zonotope.gauge(np.array([0.5, 0.0])) == pytest.approx(0.25)


def test_a_user_layout_gets_its_own_faults_and_no_paper_faults():
    five = Layout("five", np.hstack([allocators.ODIN_EFFECTIVENESS, [[0.25], [0.0], [0.1]]]))
    cases = build_cases((ODIN, five), **SMALL)
    faults = {c.fault for c in cases.cases if c.layout == "five"}
    assert {"healthy", "dead-5"} <= faults and not any(f.startswith("table-") for f in faults)
    assert all(len(c.weights) == 5 for c in cases.cases if c.layout == "five")
    assert cases.layout("five") is five


def test_a_layout_that_is_not_over_actuated_is_rejected():
    with pytest.raises(allocators.EffectivenessError, match="more DOFs"):
        Layout("bad", np.ones((3, 2)))


def test_select_keeps_the_cases_whose_id_matches_a_pattern():
    cases = build_cases(**SMALL).select(["odin/table-*/*", "odin/healthy/grid-00[0-2]"])
    assert {c.fault for c in cases.cases} == {"table-1", "table-2", "healthy"}
    assert [c.id for c in cases.cases if c.fault == "healthy"] == [
        f"odin/healthy/grid-00{i}" for i in range(3)
    ]
    assert list(cases.groups()) == [("odin", "healthy"), ("odin", "table-1"), ("odin", "table-2")]


@pytest.mark.parametrize(
    "patterns",
    [
        ["odin/table-*/*"],
        ["planar-six/dead-2/boundary-00[13]", "odin/healthy/paper", "*/partial-01/beyond-*"],
    ],
)
def test_building_with_patterns_keeps_exactly_what_select_keeps(patterns):
    from plant import layouts

    chosen = (ODIN, Layout("planar-six", layouts.planar_six()))
    assert build_cases(chosen, patterns=patterns).cases == build_cases(chosen).select(patterns).cases


def test_patterns_that_match_nothing_are_refused_before_any_set_is_built(monkeypatch):
    from benchmarks import cases as module

    def no_set(*args, **kwargs):
        raise AssertionError("an attainable set was built")

    monkeypatch.setattr(module, "attainable", no_set)
    with pytest.raises(ValueError, match="no case id matches nowhere/"):
        build_cases(patterns=["nowhere/*"])


def test_a_layout_s_bounds_set_its_cases_linf_optimum_as_the_lp_says():
    bounded = Layout("odin-bounded", ODIN.effectiveness, (-0.5, 1.0))
    for case in build_cases([bounded], patterns=["*/dead-2/random-00*", "*/table-1/*"]).cases:
        weights = np.array(case.weights)
        a = ODIN.effectiveness * weights
        lp = linprog(  # min t s.t. B W T = tau, -0.5 t <= T <= t
            np.r_[np.zeros(4), 1.0],
            A_ub=np.block([[np.eye(4), -np.ones((4, 1))], [-np.eye(4), -0.5 * np.ones((4, 1))]]),
            b_ub=np.zeros(8),
            A_eq=np.c_[a, np.zeros(3)],
            b_eq=np.array(case.demand),
            bounds=[(None, None)] * 4 + [(0, None)],
        )
        assert case.linf_optimum == pytest.approx(lp.x[-1], rel=1e-8, abs=1e-10), case.id
