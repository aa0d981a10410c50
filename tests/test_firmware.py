"""The firmware baselines (ardusub, px4, px4-desaturate), ArduSub's frames, and the what-it-loses report.

Oracles: mixes worked by hand from the firmware's rules (allocators/ardusub.py and px4.py cite them), the
frames' sign patterns against the BlueROV2 Heavy's independent geometry, and scipy's HiGHS for t*.
"""

from __future__ import annotations

import numpy as np
import pytest

import allocators
from allocators import Outcome
from auv_alloc import firmware
from plant import vehicles
from plant.frames import ARDUSUB_FRAMES, from_ardusub
from tests.oracles import utilisation_lp

VECTORED = from_ardusub("vectored-6dof")
#: tau = (X, Y, Z, K, M, N); on the vectored-6DOF table B F = I, so the axis commands are tau itself.
DEMAND = np.array([0.5, 0.5, 0.8, 0.4, 0.0, 0.5])


def _ardusub(mixing: str, lower: float = -1.0) -> allocators.Allocator:
    return allocators.create(
        "ardusub", VECTORED.effectiveness, factors=VECTORED.axis_factors, mixing=mixing, bounds=(lower, 1.0)
    )


def test_vectored_6dof_table_makes_the_axis_commands_the_demand():
    np.testing.assert_allclose(VECTORED.effectiveness @ VECTORED.axis_factors, np.eye(6), atol=1e-15)


def test_ardusub_divides_each_group_by_its_largest_output_as_the_vectored_6dof_rule():
    # horizontals: o = 0.5 (X) + 0.5 (Y) + 0.5 (N) factors = (0.5, -1.5, 0.5, 0.5) -> / 1.5
    # verticals: o = 0.8 (Z) + 0.4 roll (1, -1, 1, -1) = (1.2, 0.4, 1.2, 0.4) -> / 1.2
    result = _ardusub("vectored-6dof").allocate(DEMAND)
    expected = [1 / 3, -1.0, 1 / 3, 1 / 3, 1.0, 1 / 3, 1.0, 1 / 3]
    np.testing.assert_allclose(result.thrust, expected, atol=1e-15)
    assert result.outcome is Outcome.GROUP_SCALED
    np.testing.assert_allclose(result.achieved, VECTORED.effectiveness @ result.thrust, atol=1e-15)


def test_ardusub_clips_each_motor_on_the_other_frames():
    result = _ardusub("clip").allocate(DEMAND)
    np.testing.assert_allclose(result.thrust, [0.5, -1.0, 0.5, 0.5, 1.0, 0.4, 1.0, 0.4], atol=1e-15)
    assert result.outcome is Outcome.TRUNCATED


def test_ardusub_limits_the_throttle_command_before_mixing():
    result = _ardusub("vectored-6dof").allocate([0.0, 0.0, 1.5, 0.0, 0.0, 0.0])
    np.testing.assert_allclose(result.thrust, [0, 0, 0, 0, 1, 1, 1, 1], atol=1e-15)
    assert result.outcome is Outcome.TRUNCATED  # the throttle, not an output, was limited


def test_ardusub_scales_a_group_by_its_utilisation_under_asymmetric_bounds():
    # horizontals (0.5, -1.5, 0.5, 0.5) with lower -0.5: utilisation 1.5 / 0.5 = 3
    result = _ardusub("vectored-6dof", lower=-0.5).allocate(DEMAND)
    np.testing.assert_allclose(result.thrust[:4], [1 / 6, -0.5, 1 / 6, 1 / 6], atol=1e-15)
    assert np.all(result.thrust >= -0.5)


def test_ardusub_leaves_an_unsaturated_mix_alone_and_meets_it():
    result = _ardusub("vectored-6dof").allocate(DEMAND / 4)
    assert result.outcome is Outcome.UNSATURATED and result.feasible


#: B = [[1, 0, 1], [0, 1, 1]] / 2 has B^+ = (2/3) [[2, -1], [-1, 2], [1, 1]] (worked by hand).
SMALL = np.array([[1.0, 0.0, 1.0], [0.0, 1.0, 1.0]]) / 2


def test_px4_clips_the_pseudo_inverse():
    result = allocators.create("px4", SMALL).allocate([1.5, 0.0])  # B^+ tau = (2, -1, 1)
    np.testing.assert_allclose(result.thrust, [1.0, -1.0, 1.0], atol=1e-15)
    np.testing.assert_allclose(result.achieved, [1.0, 0.0], atol=1e-15)
    assert result.outcome is Outcome.TRUNCATED


def test_px4_desaturates_the_lowest_priority_axis_first_then_the_next():
    # T = (2, -1, 1). Axis 1, v = (2/3)(-1, 2, 1): k = (1 - 2) / (-2/3) = 1.5 -> (1, 1, 2); half of
    # k = (1 - 2) / (2/3) = -1.5 -> (1.5, 0, 1.5). Axis 0, v = (2/3)(2, -1, 1): k_min = (1 - 1.5) / (2/3)
    # = -0.75 -> (0.5, 0.5, 1); then nothing is saturated.
    result = allocators.create("px4-desaturate", SMALL, priority=(1, 0)).allocate([1.5, 0.0])
    np.testing.assert_allclose(result.thrust, [0.5, 0.5, 1.0], atol=1e-15)
    np.testing.assert_allclose(result.achieved, [0.75, 0.75], atol=1e-15)
    assert result.outcome is Outcome.DESATURATED


def test_px4_default_priority_is_px4s_axis_order():
    allocator = allocators.create("px4-desaturate", VECTORED.effectiveness)
    assert allocator.priority == (5, 1, 0, 2, 4, 3)  # yaw, Y, X, Z, pitch, roll
    with pytest.raises(allocators.OptionError, match="priority"):
        allocators.create("px4-desaturate", SMALL, priority=(0, 0))


def test_ardusub_frames_have_the_firmwares_motor_counts_and_axes():
    shapes = {name: from_ardusub(name).effectiveness.shape for name in ARDUSUB_FRAMES}
    assert shapes == {
        "bluerov1": (6, 6),
        "vectored": (5, 6),  # no pitch
        "vectored-6dof": (6, 8),
        "vectored-6dof-90deg": (6, 8),
        "simplerov": (4, 5),  # X, Y, Z, N
    }
    assert from_ardusub("vectored").axes == ("X", "Y", "Z", "K", "N")
    with pytest.raises(KeyError, match="known"):
        from_ardusub("octo")


def test_vectored_6dof_table_pushes_the_heavys_thrusters_the_way_its_geometry_does():
    heavy = vehicles.get("bluerov2-heavy").effectiveness
    table = VECTORED.table  # (8, 6) in X, Y, Z, K, M, N
    for axis, motors in ((0, range(4)), (1, range(4)), (5, range(4)), (2, range(4, 8))):
        assert np.all(np.sign(table[list(motors), axis]) == np.sign(heavy[axis, list(motors)]))
    for axis in (3, 4):  # roll and pitch: the verticals
        assert np.all(np.sign(table[4:, axis]) == np.sign(heavy[axis, 4:]))


LAYOUTS = [*(f"ardusub-{name}" for name in ARDUSUB_FRAMES), "bluerov2-heavy"]


@pytest.mark.parametrize("name", LAYOUTS)
def test_exact_allocator_meets_every_attainable_demand_on_every_frame(name):
    spec = firmware.layout(name)
    gauge = allocators.attainable(spec.effectiveness, bounds=spec.bounds)
    demands = firmware.draw_demands(gauge, 60, seed=3)
    linf = spec.create("linf")
    lower, upper = spec.bounds
    attainable = 0
    for demand in demands:
        if utilisation_lp(spec.effectiveness, demand, lower, upper) < 1.0 - 1e-6:
            attainable += 1
            result = linf.allocate(demand)
            assert result.feasible, f"{name}: {result.status}"
    assert attainable >= 5  # the draw reaches inside the set


@pytest.mark.parametrize("name", LAYOUTS)
@pytest.mark.parametrize("mixer", ["ardusub", "px4", "px4-desaturate"])
def test_baselines_achieved_is_what_their_thrusts_produce(name, mixer):
    spec = firmware.layout(name)
    rng = np.random.default_rng(5)
    demands = rng.uniform(-1.5, 1.5, size=(50, spec.effectiveness.shape[0]))
    weights = rng.choice([0.0, 0.5, 1.0], size=(50, spec.effectiveness.shape[1]))
    batch = spec.create(mixer).allocate_many(demands, weights)
    lower, upper = spec.bounds
    assert np.all((batch.thrust >= lower) & (batch.thrust <= upper))
    np.testing.assert_allclose(batch.achieved, (weights * batch.thrust) @ spec.effectiveness.T, atol=1e-12)
    assert set(np.unique(batch.outcome)) <= {int(o) for o in Outcome}


def test_comparison_scores_the_exact_map_as_losing_nothing():
    comparison = firmware.compare("ardusub-vectored-6dof", count=2000, seed=1)
    table = comparison.table
    assert table.loc["linf", "met"] == 1.0 and table.loc["linf", "turn_max"] < 1e-9  # round-off only
    assert table.loc["ardusub", "met"] < 1.0 and table.loc["ardusub", "turn_median"] > 0.0
    assert 0 < comparison.attainable < comparison.count
    assert "2000 demands" in comparison.describe()


def test_scores_of_a_hand_made_answer():
    demands = np.array([[1.0, 0.0], [0.0, 2.0]])
    achieved = np.array([[1.0, 0.0], [1.0, 1.0]])  # the second turned by 45 deg, half delivered
    scores = firmware.score(achieved, demands, optimum=np.array([0.5, 2.0]))
    assert scores["met"] == 1.0  # only the first is attainable, and it is met
    assert scores["turn_median"] == pytest.approx(45.0)
    assert scores["delivered"] == pytest.approx(0.75)  # median of 1 and 2 / 4


def test_figure_draws_one_slice_per_axis_pair_and_the_turns():
    fig = firmware.figure("ardusub-simplerov", mixers=("ardusub", "linf"), count=2000)
    titles = [axes.get_title() for axes in fig.axes]
    assert titles == ["X-Y slice", "X-Z slice", "Z-N slice", "attainable demands turned by at most"]
    labels = {line.get_label() for line in fig.axes[0].lines}
    assert {"ardusub", "linf"} <= labels
    turns = {line.get_label(): line for line in fig.axes[-1].lines}
    # exact: every attainable demand met, none turned, so its curve reaches 1 at 0 degrees
    assert max(turns["linf"].get_xdata()) == 0.0 and turns["linf"].get_ydata()[-1] == pytest.approx(1.0)


def test_a_mixer_that_reaches_every_axis_pair_slice_still_turns_mixed_demands():
    # ArduSub's vectored-6DOF frame: each mixer's projected reach covers all 15 axis-pair slices (area
    # within 0.2 % of the exact slice's) while compare() finds only 82 % of attainable demands met
    spec = firmware.layout("ardusub-vectored-6dof")
    exact = firmware.slice_boundaries(spec, (0, 3), ("ardusub",), points=181)

    def area(curve: np.ndarray) -> float:
        x, y = curve.T
        return 0.5 * abs(np.dot(x, np.roll(y, 1)) - np.dot(y, np.roll(x, 1)))

    assert area(exact["ardusub"]) == pytest.approx(area(exact["attainable"]), rel=2e-3)
    gauge = allocators.attainable(spec.effectiveness, bounds=spec.bounds)
    turns = firmware.attainable_turns(spec, "ardusub", firmware.attainable_demands(gauge, count=4000))
    assert 0.7 < np.mean(turns == 0.0) < 0.9 and turns.max() > 1.0


@pytest.mark.parametrize("name", ["px4", "ardusub"])
def test_a_per_call_box_clips_the_mix_as_firmware_would(name):
    allocator = allocators.create(name, SMALL, **({"mixing": "clip"} if name == "ardusub" else {}))
    free = allocator.allocate([0.3, 0.0])
    boxed = allocator.allocate([0.3, 0.0], lower=[-1.0, -1.0, 0.5], upper=[0.1, 1.0, 1.0])
    np.testing.assert_allclose(boxed.thrust, np.clip(free.thrust, [-1, -1, 0.5], [0.1, 1, 1]), atol=1e-15)
    assert boxed.outcome is Outcome.TRUNCATED and boxed.fallback is None
