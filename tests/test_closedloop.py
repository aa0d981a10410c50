"""Sec. 5 in closed loop: scenarios, the harness, fault accommodation, the controller comparison, determinism.

Each full run is ~3000-6000 steps; runs are shared through module-scoped fixtures.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
import pandas as pd
import pytest

from closedloop import Circle, Samples, Scenario, Sinusoid, metrics, scenarios, simulate
from closedloop.metrics import time_to_band
from plant import healthy

LEADING_COLUMNS = ["t", "x", "y", "psi", "x_d", "y_d", "psi_d", "u", "v", "r"]
NN_SCALED = {"k_v": 300.0, "k_p": 450.0, "learning_rate": 100.0}  # see controllers.rbf_nn


@pytest.fixture(scope="module")
def circle() -> dict[str, pd.DataFrame]:
    return {
        "linf": simulate("circle", allocator="linf"),
        "none": simulate("circle", allocator="pinv", fault_knowledge="none"),
    }


@pytest.fixture(scope="module")
def sinusoid() -> dict[str, pd.DataFrame]:
    return {
        "linf": simulate("sinusoid", allocator="linf"),
        "none": simulate("sinusoid", allocator="pinv", fault_knowledge="none"),
    }


@pytest.fixture(scope="module")
def hybrid_runs() -> dict[str, pd.DataFrame]:
    return {name: simulate(name, allocator="hybrid") for name in ("circle", "sinusoid")}


@pytest.fixture(scope="module")
def comparison() -> dict[str, pd.DataFrame]:
    runs = {
        name: simulate("comparison", allocator="linf", controller=name)
        for name in ("cascaded", "adaptive", "rbf-nn")
    }
    runs["rbf-nn scaled"] = simulate(
        "comparison", allocator="linf", controller="rbf-nn", controller_options=NN_SCALED
    )
    return runs


# -- scenarios and trajectories ------------------------------------------------------------------


def test_scenarios_start_from_the_papers_postures():
    circle0 = scenarios.get("circle").trajectory.sample(np.zeros(1)).eta[0]
    sinus0 = scenarios.get("sinusoid").trajectory.sample(np.zeros(1)).eta[0]
    np.testing.assert_allclose(circle0, [0.0, -1.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(sinus0, [0.0, 0.0, 1.3734], atol=5e-5)  # Sec. 5.2: atan2(1, 0.2)
    # The paper's initial errors use both signs: Sec. 5.2's (0.5, 2, 1.3734) is eta_d - eta,
    # Sec. 5.1's (-0.5, -1, 0) is eta - eta_d.
    np.testing.assert_allclose(sinus0 - scenarios.get("sinusoid").initial, [0.5, 2.0, 1.3734], atol=5e-5)
    np.testing.assert_allclose(np.subtract(scenarios.get("circle").initial, circle0), [-0.5, -1.0, 0.0])
    assert scenarios.get("comparison").initial == (0.0, -1.5, 0.0)
    with pytest.raises(KeyError, match="valid names"):
        scenarios.get("figure-eight")


@pytest.mark.parametrize(
    "trajectory", [Circle(), Circle(radius=2.0, rate=0.3, centre=(1.0, 2.0)), Sinusoid()]
)
def test_trajectory_derivatives_match_central_differences(trajectory):
    t, h = np.linspace(0.3, 25.0, 40), 1e-5
    now, plus, minus = trajectory.sample(t), trajectory.sample(t + h), trajectory.sample(t - h)
    np.testing.assert_allclose(now.eta_dot, (plus.eta - minus.eta) / (2 * h), atol=1e-6)
    np.testing.assert_allclose(now.eta_ddot, (plus.eta_dot - minus.eta_dot) / (2 * h), atol=1e-5)


def test_sinusoid_heading_is_unwrapped_and_follows_the_path():
    samples = Sinusoid().sample(np.arange(0.0, 60.0, 0.01))
    assert np.max(np.abs(np.diff(samples.eta[:, 2]))) < 0.05
    speed = np.hypot(samples.eta_dot[:, 0], samples.eta_dot[:, 1])
    np.testing.assert_allclose(samples.eta_dot[:, 0], speed * np.cos(samples.eta[:, 2]), atol=1e-12)


# -- the harness --------------------------------------------------------------------------------------


def test_one_row_per_step_with_the_documented_columns(circle):
    run = circle["linf"]
    assert len(run) == 3000 and list(run.columns[:10]) == LEADING_COLUMNS
    for column in (
        "u_c",
        "e_x",
        "e_pos",
        "demand_X",
        "achieved_N",
        "applied_Y",
        "thrust_4",
        "weight_1",
        "known_weight_3",
        "status",
        "solve_time",
        "feasible",
    ):
        assert column in run.columns
    assert run.attrs == {
        "scenario": "circle",
        "vehicle": "odin",
        "dofs": 3,
        "thrusters": 4,
        "controller": "cascaded",
        "allocator": "linf",
        "fault_knowledge": "true",
        "conditions": "ideal",
        "seed": 0,
        "dt": 0.01,
        "integrator": "rk4",
        "rate_box": False,
        "bounds": ([-1.0] * 4, [1.0] * 4),
    }
    np.testing.assert_allclose(run["t"].iloc[[0, -1]], [0.0, 29.99])
    np.testing.assert_array_equal(run[[f"weight_{i}" for i in range(1, 5)]].iloc[0], [0, 1, 1, 1])
    assert (run["thrust_1"][run["t"] <= 10.0] == 0.0).all()  # the accommodating allocator spares the dead one


def test_without_accommodation_the_allocator_believes_healthy_thrusters(circle):
    run = circle["none"]
    assert run.attrs["allocator"] == "pinv"
    assert (run[[f"known_weight_{i}" for i in range(1, 5)]] == 1.0).all().all()
    early = run[run["t"] < 10.0]
    gap = np.abs(
        early[["achieved_X", "achieved_Y", "achieved_N"]].to_numpy()
        - early[["applied_X", "applied_Y", "applied_N"]].to_numpy()
    )
    assert gap.max() > 0.1  # what it reports is not what the vehicle gets
    m = metrics(run)
    assert m["unapplied_fraction"] > m["unmet_fraction"]


@pytest.mark.parametrize("name", ["cascaded", "adaptive", "rbf-nn scaled"])
def test_without_faults_each_controller_holds_the_circle_within_5_cm_after_10_s(comparison, name):
    run = comparison[name]
    assert run["e_pos"][run["t"] >= 10.0].max() < 0.05


def test_rbf_nn_with_the_papers_si_gains_cannot_hold_odin(comparison):
    """The documented finding of controllers.rbf_nn: K_v = 6 N s/m is no match for 187.5 kg."""
    assert comparison["rbf-nn"]["e_pos"][comparison["rbf-nn"]["t"] >= 10.0].max() > 0.5


def test_cascaded_converges_faster_than_both_baselines(comparison):
    """Sec. 5.3 / Fig. 15: time into the 5 cm band and integral of the error."""
    band = {name: metrics(run)["time_to_band"] for name, run in comparison.items()}
    iae = {name: metrics(run)["iae_position"] for name, run in comparison.items()}
    for baseline in ("adaptive", "rbf-nn"):
        assert band["cascaded"] < np.nan_to_num(band[baseline], nan=math.inf)
        assert iae["cascaded"] < iae[baseline]


@pytest.mark.parametrize("scenario", ["circle", "sinusoid"])
def test_accommodation_cuts_the_rms_error_of_the_last_20_s_at_least_fivefold(scenario, circle, sinusoid):
    runs = {"circle": circle, "sinusoid": sinusoid}[scenario]
    with_fa, without = metrics(runs["linf"]), metrics(runs["none"])
    assert without["rms_position_error"] >= 5.0 * with_fa["rms_position_error"]
    assert with_fa["peak_thrust"] == 1.0  # the manoeuvre does reach the thrust limit


@pytest.mark.parametrize("scenario", ["circle", "sinusoid"])
def test_hybrid_accommodation_also_cuts_the_error_fivefold(scenario, hybrid_runs, circle, sinusoid):
    runs = {"circle": circle, "sinusoid": sinusoid}[scenario]
    hybrid, none = (metrics(r)["rms_position_error"] for r in (hybrid_runs[scenario], runs["none"]))
    assert none >= 5.0 * hybrid


@pytest.mark.parametrize("scenario", ["circle", "sinusoid"])
def test_linf_and_hybrid_track_equally_once_the_demand_is_attainable(scenario, hybrid_runs, circle, sinusoid):
    """Where the demand is attainable both deliver it exactly, so the last-20-s errors agree to 10 %.

    The issue asks that linf track "at least as well" as hybrid. Measured, that holds on the circle for the
    max error, the integrated error, the time to the 5 cm band and the unmet fraction, but NOT everywhere:
    during the unattainable start of the sinusoid (thruster 1 dead) hybrid's truncation reaches the band
    sooner than linf's direction-preserving scaling. The circle claim is pinned below; the sinusoid's
    reverse result is pinned too, so a change that alters either shows up.
    """
    runs = {"circle": circle, "sinusoid": sinusoid}[scenario]
    linf, hybrid = metrics(runs["linf"]), metrics(hybrid_runs[scenario])
    assert linf["rms_position_error"] == pytest.approx(hybrid["rms_position_error"], rel=0.1)
    assert max(linf["rms_position_error"], hybrid["rms_position_error"]) < 1e-3
    if scenario == "circle":
        for key in ("max_position_error", "iae_position", "time_to_band", "unmet_fraction"):
            assert linf[key] <= hybrid[key], key
    else:
        assert hybrid["time_to_band"] < linf["time_to_band"]


def test_without_anti_windup_the_integrators_lose_the_circle(circle):
    assert metrics(simulate("circle", allocator="linf", anti_windup=False))["rms_position_error"] > 0.5
    assert metrics(circle["linf"])["rms_position_error"] < 1e-3


def _identical(a: pd.DataFrame, b: pd.DataFrame) -> None:
    """Bit-identical except solve_time, the one wall-clock column."""
    pd.testing.assert_frame_equal(
        a.drop(columns="solve_time"), b.drop(columns="solve_time"), check_exact=True
    )


def test_same_arguments_give_bit_identical_frames(circle):
    _identical(simulate("circle", allocator="linf"), circle["linf"])


def test_seeded_qpso_runs_are_bit_identical_and_the_seed_matters():
    """The sinusoid makes hybrid call QPSO from t = 22 s on; equal seeds repeat it bit for bit."""
    first, again, other = (simulate("sinusoid", allocator="hybrid", duration=25.0, seed=s) for s in (4, 4, 5))
    assert first["status"].str.startswith("qpso").sum() > 10
    _identical(first, again)
    thrust = [f"thrust_{i}" for i in range(1, 5)]
    assert not first[thrust].equals(other[thrust])


def test_casadi_integrated_run_agrees_with_rk4():
    rk4 = simulate("comparison", allocator="linf", duration=2.0)
    cvodes = simulate("comparison", allocator="linf", duration=2.0, integrator="casadi")
    np.testing.assert_allclose(
        cvodes[["x", "y", "psi", "u", "v", "r"]], rk4[["x", "y", "psi", "u", "v", "r"]], atol=1e-6
    )


@dataclass(frozen=True)
class Line:
    """A user's own trajectory: straight at 0.3 m/s along 30 deg, nose forward."""

    def sample(self, times: np.ndarray) -> Samples:
        heading = math.radians(30.0)
        t = np.asarray(times)
        eta = np.column_stack(
            [0.3 * t * math.cos(heading), 0.3 * t * math.sin(heading), np.full_like(t, heading)]
        )
        rate = np.tile([0.3 * math.cos(heading), 0.3 * math.sin(heading), 0.0], (t.size, 1))
        return Samples(eta, rate, np.zeros_like(eta))


def test_a_user_defined_scenario_runs_without_touching_the_harness():
    mine = Scenario("line", Line(), initial=(0.0, -0.3, 0.0), duration=15.0, faults=healthy())
    run = simulate(mine, allocator="linf")
    assert run.attrs["scenario"] == "line" and run["e_pos"].iloc[-1] < 0.01
    faulty = replace(mine, faults=scenarios.get("circle").faults)
    assert simulate(faulty, allocator="linf", duration=1.0)["weight_1"].iloc[0] == 0.0


# -- metrics ------------------------------------------------------------------------------------------


def _synthetic() -> pd.DataFrame:
    t = np.arange(10) * 1.0
    e_pos = np.array([1.0, 0.5, 0.2, 0.04, 0.06, 0.03, 0.02, 0.03, 0.01, 0.02])
    frame = pd.DataFrame(
        {
            "t": t,
            "e_pos": e_pos,
            "e_psi": -0.1 * np.ones(10),
            "thrust_1": np.linspace(-0.9, 0.2, 10),
            "thrust_2": np.zeros(10),
            "demand_X": np.ones(10),
            "applied_X": np.r_[np.zeros(3), np.ones(7)],
            **{f"{kind}_{axis}": np.zeros(10) for kind in ("demand", "applied") for axis in "YN"},
            "feasible": np.r_[np.zeros(2, bool), np.ones(8, bool)],
            "solve_time": np.full(10, 2e-5),
        }
    )
    frame.attrs["dt"] = 1.0
    return frame


def test_metrics_on_a_hand_made_run():
    m = metrics(_synthetic(), window=4.0)  # the final 4 s: t = 6, 7, 8, 9
    np.testing.assert_allclose(
        m["rms_position_error"], math.sqrt((0.02**2 + 0.03**2 + 0.01**2 + 0.02**2) / 4)
    )
    assert m["max_position_error"] == 0.03
    np.testing.assert_allclose([m["rms_heading_error"], m["max_heading_error"]], [0.1, 0.1])
    np.testing.assert_allclose(m["iae_position"], 1.91)
    np.testing.assert_allclose(m["iae_heading"], 1.0)
    assert m["time_to_band"] == 5.0  # 0.04 at t = 3 does not count: it leaves the band again at t = 4
    assert m["peak_thrust"] == 0.9
    np.testing.assert_allclose([m["unmet_fraction"], m["unapplied_fraction"]], [0.2, 0.3])
    np.testing.assert_allclose([m["allocator_time"], m["allocator_time_per_step"]], [2e-4, 2e-5])


def test_time_to_band_is_nan_when_the_error_ends_outside():
    assert math.isnan(time_to_band(np.arange(3.0), np.array([0.1, 0.01, 0.2])))
    assert time_to_band(np.arange(3.0), np.array([0.01, 0.01, 0.01])) == 0.0


#: The paper's circle (Sec. 5.1, T_m = 80 N, dt = 0.01 s, RK4, ideal, cascaded): RMS position error over
#: the last 20 s [m], as the issue states them (4 digits) and as measured at commit 5c0a22d, before the
#: loops were merged (every digit printed by repr); the merged loop must give them to 1e-6 relative.
PAPER_CIRCLE_RMS = {
    ("linf", "true"): (3.640e-5, 3.640119842446406e-05),
    ("hybrid", "true"): (3.370e-5, 3.370138315715613e-05),
    ("pinv", "none"): (0.02491, 0.024908817148274216),
}


@pytest.mark.parametrize("case", list(PAPER_CIRCLE_RMS), ids=lambda c: c[0])
def test_the_papers_circle_keeps_its_rms_errors(case, circle, hybrid_runs):
    allocator, knowledge = case
    run = {("linf", "true"): circle["linf"], ("pinv", "none"): circle["none"]}.get(case)
    if run is None:
        run = hybrid_runs["circle"]
    assert run.attrs["allocator"] == allocator and run.attrs["fault_knowledge"] == knowledge
    stated, before = PAPER_CIRCLE_RMS[case]
    rms = metrics(run)["rms_position_error"]
    assert rms == pytest.approx(before, rel=1e-6)
    assert rms == pytest.approx(stated, rel=5e-4)  # the 4 significant digits
