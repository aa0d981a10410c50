"""The vehicle file (plant.vehicle_file): the shipped Heavy against the built-in vehicle (the oracle), the
writer round trip, the firmware frames in place of thrusters, and one error per bad key."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from plant import vehicles
from plant.frames import from_ardusub
from plant.t200 import T200_16V_CONSERVATIVE
from plant.thrusters import normalise
from plant.vehicle_file import VehicleFileError, dumps, load, loads, resolve

EXAMPLES = Path(__file__).resolve().parents[1] / "examples" / "vehicles"
HEAVY = vehicles.get("bluerov2-heavy")

MINIMAL = """
format = 1
name = "box"
[thruster_model]
forward_max = 10.0
reverse_max = 5.0
[[thrusters]]
position = [1.0, 0.0, 0.0]
axis = [0.0, 1.0, 0.0]
[[thrusters]]
position = [-1.0, 0.0, 0.0]
axis = [0.0, 1.0, 0.0]
[[thrusters]]
position = [0.0, 0.0, 0.0]
axis = [2.0, 0.0, 0.0]
"""


def test_the_shipped_heavy_file_reproduces_the_built_in_heavy():
    read = load(EXAMPLES / "bluerov2-heavy.toml")
    assert read.vehicle is not None and not read.allocation_only
    np.testing.assert_allclose(read.effectiveness, HEAVY.effectiveness, rtol=0, atol=1e-15)
    np.testing.assert_allclose(read.vehicle.force_scale, HEAVY.force_scale, rtol=1e-14)
    for mine, theirs in zip(read.bounds, HEAVY.bounds, strict=True):
        np.testing.assert_array_equal(mine, theirs)
    assert read.vehicle.parameters == HEAVY.parameters  # every field but the description
    assert read.thrusters is not None and read.thrusters.model == HEAVY.thrusters.model
    assert read.thrusters.names == HEAVY.thrusters.names


def test_the_allocation_only_example_is_6_by_8_with_its_asymmetric_bounds():
    read = load(EXAMPLES / "six-dof-eight.toml")
    assert read.allocation_only and read.effectiveness.shape == (6, 8)
    np.testing.assert_array_equal(read.bounds[0], np.full(8, -0.75))  # 30 N reverse / 40 N forward
    np.testing.assert_allclose(np.abs(read.effectiveness).sum(axis=1), 1.0)


def test_dumps_round_trips_a_vehicle_exactly():
    text = dumps(HEAVY, name="heavy-copy")
    read = loads(text)
    assert read.vehicle is not None and read.name == "heavy-copy"
    np.testing.assert_array_equal(read.effectiveness, HEAVY.effectiveness)
    assert read.vehicle.parameters == HEAVY.parameters
    assert read.thrusters is not None and read.thrusters.model == HEAVY.thrusters.model
    assert read.vehicle.reference_speed == HEAVY.reference_speed
    assert dumps(read.vehicle) == text  # the second write is the first


def test_dumps_refuses_a_built_in_name():
    with pytest.raises(ValueError, match="not built in"):
        dumps(HEAVY)


def test_a_minimal_file_gives_the_hand_computed_b_on_the_axes_it_names():
    read = loads(MINIMAL.replace('name = "box"', 'name = "box"\naxes = ["X", "Y", "N"]'))
    # columns [a; p x a]: thruster 1 at x = 1 pushing +y gives N = +1, thruster 2 at x = -1 gives N = -1
    by_hand = normalise(np.array([[0.0, 0.0, 1.0], [1.0, 1.0, 0.0], [1.0, -1.0, 0.0]]))
    np.testing.assert_allclose(read.effectiveness, by_hand, atol=1e-15)
    assert read.axes == ("X", "Y", "N") and read.allocation_only
    np.testing.assert_array_equal(read.bounds[0], np.full(3, -0.5))


def test_the_t200_preset_takes_its_lag_choice():
    text = MINIMAL.replace(
        "forward_max = 10.0\nreverse_max = 5.0", 'dynamics = "t200"\nt200_lag = "conservative"'
    )
    text = text.replace('name = "box"', 'name = "box"\naxes = ["X", "Y", "N"]')
    assert loads(text).thrusters.model == T200_16V_CONSERVATIVE


def test_an_ardusub_frame_stands_in_for_the_thrusters():
    read = loads('format = 1\nname = "sub"\n[frame]\nardusub = "vectored"\n')
    frame = from_ardusub("vectored")
    assert read.axes == frame.axes and read.frame is not None and read.thrusters is None
    np.testing.assert_array_equal(read.effectiveness, frame.effectiveness)


def test_a_px4_airframe_stands_in_for_the_thrusters_and_reads_directly(tmp_path):
    from tests.test_frames import AIRFRAME

    (tmp_path / "three.px4").write_text(AIRFRAME)
    (tmp_path / "v.toml").write_text(
        'format = 1\nname = "three"\naxes = ["X", "Y", "Z"]\n[frame]\npx4 = "three.px4"\n'
    )
    via_toml, direct = load(tmp_path / "v.toml"), load(tmp_path / "three.px4")
    assert direct.axes == ("X", "Y", "Z", "K", "M", "N") and via_toml.axes == ("X", "Y", "Z")
    np.testing.assert_allclose(
        via_toml.effectiveness, normalise(direct.thrusters.thrust_matrix[:3]), atol=1e-15
    )


def test_resolve_takes_names_frames_and_files():
    assert resolve("bluerov2-heavy").vehicle is not None
    assert resolve("ardusub-vectored-6dof").effectiveness.shape == (6, 8)
    with pytest.raises(VehicleFileError, match="odin, bluerov2-heavy, ardusub-bluerov1"):
        resolve("nautilus")


def _broken(old: str, new: str) -> str:
    assert old in MINIMAL
    return MINIMAL.replace(old, new)


@pytest.mark.parametrize(
    ("text", "named"),
    [
        (_broken("format = 1", "format = 2"), "format must be 1"),
        (_broken('name = "box"', 'name = "Box Vehicle"'), "name must be lower-case"),
        (_broken('name = "box"', 'name = "odin"'), "taken by a built-in vehicle"),
        (_broken('name = "box"', 'name = "box"\ncolour = "red"'), "unknown key colour; valid keys: format"),
        (_broken("forward_max = 10.0", "forward_max = -1.0"), "thrust limits must be positive"),
        (_broken("reverse_max = 5.0", 'reverse_max = "lots"'), "thruster_model.reverse_max must be a finite"),
        (
            _broken("reverse_max = 5.0", 'reverse_max = 5.0\ndynamics = "jet"'),
            "valid choices: none, lag, t200",
        ),
        (_broken("reverse_max = 5.0", 'reverse_max = 5.0\ndynamics = "lag"'), "time_constant is required"),
        (
            _broken("reverse_max = 5.0", "reverse_max = 5.0\nvoltage = 16"),
            "does not go with dynamics = 'none'",
        ),
        (_broken("axis = [2.0, 0.0, 0.0]", "axis = [0.0, 0.0, 0.0]"), "thrusters[2].axis is zero"),
        (_broken("axis = [2.0, 0.0, 0.0]", "axis = [2.0, 0.0]"), "thrusters[2].axis must be a list of 3"),
        (_broken("position = [1.0, 0.0, 0.0]", "position = [1.0, 0.0, nan]"), "thrusters[0].position[2]"),
        (_broken("position = [1.0, 0.0, 0.0]", "place = [1.0, 0.0, 0.0]"), "thrusters[0].place"),
        (MINIMAL, "no thruster acts on axis Z, K, M; list the axes"),
        (_broken('name = "box"', 'name = "box"\naxes = ["X", "W"]'), "axes must be a list of distinct X, Y"),
        (MINIMAL + "[rigid_body]\nmass = 1.0\n", "rigid_body.volume is required"),
        ('format = 1\nname = "s"\n[frame]\nardusub = "octo"\n', "valid choices: bluerov1, vectored"),
        ('format = 1\nname = "s"\n[frame]\npx4 = "nowhere.px4"\n', "frame.px4: cannot read"),
        ('format = 1\nname = "s"\n', "either as [[thrusters]] tables or as a [frame]"),
        ("format = 1\nname = ", "not valid TOML"),
    ],
)
def test_each_bad_key_is_one_error_naming_it(text, named):
    with pytest.raises(VehicleFileError) as caught:
        loads(text, "mine.toml")
    assert str(caught.value).startswith("mine.toml: ") and named in str(caught.value)


def test_a_rigid_body_needs_all_six_axes():
    body = dumps(HEAVY, name="h").split("[rigid_body]")[1]
    text = MINIMAL.replace('name = "box"', 'name = "box"\naxes = ["X", "Y", "N"]') + "[rigid_body]" + body
    with pytest.raises(VehicleFileError, match="all six axes"):
        loads(text)


def test_the_heavy_s_exported_px4_parameters_with_the_t200_give_back_the_built_in_heavy(tmp_path):
    from auv_alloc import export

    (tmp_path / "heavy.params").write_text(export.px4_params(HEAVY.thrusters, "heavy"))
    (tmp_path / "v.toml").write_text(
        'format = 1\nname = "px4-heavy"\n[frame]\npx4 = "heavy.params"\n[thruster_model]\ndynamics = "t200"\n'
    )
    read = load(tmp_path / "v.toml")
    np.testing.assert_allclose(read.effectiveness, HEAVY.effectiveness, atol=1e-12)
    for mine, theirs in zip(read.bounds, HEAVY.bounds, strict=True):
        np.testing.assert_array_equal(mine, theirs)
