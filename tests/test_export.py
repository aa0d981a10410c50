"""auv_alloc.export: the C99 map compiled by the system's gcc against the Python map, and the firmware files
read back by the project's own importers (plant.frames).

Tolerances, relative to the thrust scale (the bounds are at most 1 in magnitude): 1e-12 for the double
build, 1e-5 for the float build, on 1e5 demands per layout drawn on random directions at 0.2-3x the
attainable boundary (inside, on and beyond the boundary, where the map divides by t* and clips).
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from allocators import kernel_map
from auv_alloc import export, firmware
from auv_alloc.cli import main
from plant import vehicles
from plant.frames import ARDUSUB_FRAMES, from_ardusub, from_ardusub_lua, px4_airframe

GCC = shutil.which("gcc")
needs_gcc = pytest.mark.skipif(GCC is None, reason="no gcc on this machine (CI installs it)")
#: Every layout the CLI exports (ArduSub's vectored-6dof-90deg included: 658 levels, 1365 planes).
EXPLICIT = ["odin", "bluerov2-heavy", *(f"ardusub-{f}" for f in ARDUSUB_FRAMES)]
TOLERANCE = {"double": 1e-12, "float": 1e-5}
ROWS = 100_000


def _build(flat: export.FlatMap, precision: export.Precision, folder: Path) -> Path:
    prefix = f"map_{precision}"
    files = export.c_files(flat, prefix, precision)
    files[f"{prefix}_harness.c"] = export.harness(prefix, flat, precision)
    export.write(files, folder)
    program = folder / f"{prefix}_harness"
    command = [str(GCC), "-std=c99", "-O2", "-Wall", "-Wextra", "-pedantic", "-Werror", "-o", str(program)]
    subprocess.run([*command, str(folder / f"{prefix}_harness.c"), str(folder / f"{prefix}.c")], check=True)
    return program


def _compare(flat: export.FlatMap, demands: np.ndarray, expected: np.ndarray, folder: Path) -> None:
    demands.tofile(folder / "demands.bin")
    for precision, tolerance in TOLERANCE.items():
        program = _build(flat, precision, folder)
        subprocess.run([program, "eval", folder / "demands.bin", folder / "out.bin"], check=True)
        thrust = np.fromfile(folder / "out.bin").reshape(expected.shape)
        assert np.abs(thrust - expected).max() <= tolerance, precision


@needs_gcc
@pytest.mark.parametrize("name", EXPLICIT)
def test_compiled_map_gives_the_python_maps_thrust(name, tmp_path):
    spec = firmware.layout(name)
    gauge = firmware.allocators.attainable(spec.effectiveness, bounds=spec.bounds)
    demands = firmware.draw_demands(gauge, ROWS, seed=11)
    expected = spec.create("linf").prepare().solve_many(demands).thrust  # the Python map, public API
    _compare(export.flatten(spec.effectiveness, spec.bounds), demands, expected, tmp_path)


@needs_gcc
def test_compiled_map_of_given_weights_and_a_dead_thruster_gives_the_python_maps_thrust(tmp_path):
    spec = firmware.layout("bluerov2-heavy")
    weights = np.array([1.0, 0.0, 0.7, 1.0, 0.5, 1.0, 1.0, 0.9])  # thruster 1 dead, three weakened
    gauge = firmware.allocators.attainable(spec.effectiveness * weights, bounds=spec.bounds)
    demands = firmware.draw_demands(gauge, ROWS, seed=12)
    expected = spec.create("linf").prepare(weights).solve_many(demands).thrust
    _compare(export.flatten(spec.effectiveness, spec.bounds, weights), demands, expected, tmp_path)


@needs_gcc
def test_compiled_map_with_its_argmax_in_loops_gives_the_python_maps_thrust(tmp_path, monkeypatch):
    # levels with more than UNROLL_PLANES planes (none of the layouts here) find their largest score in
    # a loop instead of a tree of selects
    monkeypatch.setattr(export, "UNROLL_PLANES", 4)
    spec = firmware.layout("bluerov2-heavy")
    gauge = firmware.allocators.attainable(spec.effectiveness, bounds=spec.bounds)
    demands = firmware.draw_demands(gauge, ROWS, seed=13)
    expected = spec.create("linf").prepare().solve_many(demands).thrust
    flat = export.flatten(spec.effectiveness, spec.bounds)
    assert "for (int p = 1; p < 12; ++p) best" in export.c_files(flat, "map", "double")["map.c"]
    _compare(flat, demands, expected, tmp_path)


def test_flat_tables_count_what_a_call_evaluates():
    flat = export.flatten(firmware.layout("odin").effectiveness)
    # Odin (k = 3, m = 4): one level of 6 planes, each holding 2 of the 4 columns, so every facet ends the
    # walk. Counted by hand from the generated code:
    # multiplications: 6 dots of 2 (each normal has one zero entry, left out of the written-out top
    #   level) = 12 + 12 scores + 4 out-of-plane thrusts + a 2 x 3 solve (6) + its 2 shifts + peak t* +
    #   4 scalings = 41;
    # additions: 6 x 1 in the dots + 2 x 2 in the solve + 2 shift subtractions = 12;
    # comparisons: 3 finite + 2 for the peak + peak == 0 on the demand, 6 larger scores + 5 in the tree
    #   of the first largest + the winner's side, the lesser of 1 / t* and the peak, 8 clips = 27;
    # divisions: 3 (x = tau / peak) + 1 / t* = 4.
    assert flat.operations() == {"multiplications": 41, "additions": 12, "comparisons": 27, "divisions": 4}
    _, levels, planes = flat.worst_path()
    assert (levels, planes) == (1, 6)
    # reals: 6 x 3 normals, 12 inverse offsets, 12 x 4 out-of-plane thrusts, 12 x 2 shifts, 6 x 2 x 3 solves,
    # 8 bounds; integers: 4 columns, 6 children, 6 x 2 in-plane thrusters (the level rows are in the code)
    assert flat.table_bytes("double") == 8 * (18 + 12 + 48 + 24 + 36 + 8) + 4 * (4 + 6 + 12)


def test_flat_tables_top_level_scores_give_the_attainable_sets_gauge():
    spec = firmware.layout("bluerov2-heavy")
    flat = export.flatten(spec.effectiveness, spec.bounds)
    gauge = firmware.allocators.attainable(spec.effectiveness, bounds=spec.bounds)
    demands = np.random.default_rng(4).normal(size=(50, 6))
    top = np.array([flat.scores(demand).max() for demand in demands])  # t* = max_f g_f . tau
    np.testing.assert_allclose(top, gauge.gauge(demands), atol=1e-13)


def test_export_refuses_weights_whose_live_thrusters_lose_a_dof():
    odin = firmware.layout("odin").effectiveness
    with pytest.raises(export.ExportError, match="lose a DOF"):
        export.flatten(odin, None, np.array([1.0, 0.0, 0.0, 1.0]))  # 2 live columns cannot span 3 DOFs


def test_export_refuses_a_layout_without_tables():
    short = np.array([[1.0, 0.0, 1.0], [0.0, 1.0, 1.0], [1.0, 1.0, 2.0]])  # rank 2 of 3 rows
    with pytest.raises(export.ExportError, match="no flat tables"):
        export.flatten(short)


def test_px4_params_read_back_as_the_vehicles_geometry():
    heavy = vehicles.get("bluerov2-heavy")
    airframe = px4_airframe(export.px4_params(heavy.thrusters, "bluerov2-heavy"))
    np.testing.assert_allclose(airframe.thrusters.thrust_matrix, heavy.thrusters.thrust_matrix, atol=1e-15)
    assert np.all(airframe.thrust_coefficients == heavy.thrusters.model.forward_max)
    assert airframe.reversible.all()


@pytest.mark.parametrize("frame", list(ARDUSUB_FRAMES))
def test_factor_script_reads_back_as_the_frames_table(frame):
    table = from_ardusub(frame)
    text = export.ardusub_lua(export.ardusub_factors(table.axis_factors, table.axes), frame)
    np.testing.assert_array_equal(from_ardusub_lua(text).factors, table.factors)


def test_factor_script_reader_refuses_a_broken_script():
    with pytest.raises(ValueError, match="once each"):
        from_ardusub_lua("Motors_6DoF:add_motor(1, 0, 0, 1, 0, 1, 0, true, 1)\n")
    with pytest.raises(ValueError, match="9 arguments"):
        from_ardusub_lua("Motors_6DoF:add_motor(0, 0, 0, 1)\n")
    with pytest.raises(ValueError, match="finite"):
        from_ardusub_lua("Motors_6DoF:add_motor(0, nan, 0, 1, 0, 1, 0, true, 1)\n")


def test_cli_export_writes_the_c_files_and_says_their_cost(tmp_path, capsys):
    assert main(["export", "--vehicle", "odin", "--format", "c", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "worst case per call: 41 multiplications" in out
    names = {path.name for path in tmp_path.iterdir()}
    assert {"odin_linf_f64.h", "odin_linf_f64.c", "odin_linf_f32.c", "odin_linf_f64_harness.c"} <= names


def test_cli_export_refuses_what_it_cannot_write(tmp_path, capsys):
    assert (
        main(["export", "--vehicle", "odin", "--allocator", "qp", "--format", "c", "--out", str(tmp_path)])
        == 2
    )
    assert "only linf" in capsys.readouterr().err
    args = ["export", "--vehicle", "ardusub-vectored", "--format", "px4-params", "--out", str(tmp_path)]
    assert main(args) == 2
    assert "geometry" in capsys.readouterr().err


def test_cli_compare_firmware_refuses_a_draw_too_large_before_any_work(capsys):
    assert main(["compare-firmware", "--vehicle", "odin", "--demands", "100000000"]) == 2
    assert "--demands" in capsys.readouterr().err


def test_cli_compare_firmware_prints_the_draw_and_writes_the_figure(tmp_path, capsys):
    args = ["compare-firmware", "--vehicle", "ardusub-simplerov", "--demands", "300", "--out", str(tmp_path)]
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "300 demands on uniform random directions at 0.2-3x the attainable boundary" in out
    assert (tmp_path / "firmware_loss.csv").exists() and (tmp_path / "firmware_slices.png").exists()


@needs_gcc
def test_export_speed_benchmark_times_the_same_answers():
    from benchmarks.export_speed import export_speed

    table = export_speed(count=300, repeats=1, rounds=1)
    builds = ["C double", "C float", "C double, -march=native", "C float, -march=native"]
    pythons = ["plan.thrust (Python, numba kernel)", "plan.thrust (Python, numpy)"]
    if not kernel_map.COMPILED:
        pythons = ["plan.thrust (Python)"]
    assert list(table.index) == [*pythons, *builds]  # the baseline first: what a user with [all] gets
    for row in pythons + builds:
        assert table.loc[row, "max_difference"] <= TOLERANCE["float" if "float" in row else "double"]
    assert np.all(table["ns_per_call"] > 0.0)
    assert table["speedup"].iloc[0] == 1.0
