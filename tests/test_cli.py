"""``auv-alloc``: run in-process through ``auv_alloc.cli.main``."""

from __future__ import annotations

import argparse
import itertools
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import allocators
from auv_alloc import cli


def run(capsys, *argv: str) -> tuple[int, str, str]:
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_list_names_every_registered_allocator(capsys):
    code, out, _ = run(capsys, "list")
    assert code == 0
    assert [line.split()[0] for line in out.splitlines()] == allocators.names()


def test_allocate_prints_linf_s_table_1_answer(capsys):
    code, out, _ = run(
        capsys, "allocate", "--demand", "0.41", "0.35", "0.27", "--weights", "0.5", "1", "1", "1"
    )
    fields = dict(line.split(maxsplit=1) for line in out.splitlines())
    assert code == 0
    assert fields["thrust"] == "[0.826667 0.693333 0.533333 -0.826667]"  # Table 1, QPSO column
    assert fields["achieved"] == "[0.41 0.35 0.27]"
    assert fields["feasible"] == "True" and fields["status"] == "optimal"
    assert fields["time"].endswith("µs)") and "median of 5 warm calls; first call" in fields["time"]


def test_negative_numbers_are_demands_not_options(capsys):
    # linf is odd: T(-tau) = -T(tau), so the negated Table 1 demand gets the negated QPSO column
    argv = ["allocate", "--demand", "-0.41", "-3.5e-1", "-0.27", "--weights", "0.5", "1", "1", "1"]
    code, out, err = run(capsys, *argv)
    fields = dict(line.split(maxsplit=1) for line in out.splitlines())
    assert code == 0, err
    assert fields["thrust"] == "[-0.826667 -0.693333 -0.533333 0.826667]"


def test_allocate_passes_options_to_the_allocator(capsys):
    argv = ["allocate", "--demand", "0.41", "0.35", "0.27", "--weights", "0.5", "1", "1", "1"]
    code, out, _ = run(capsys, *argv, "--allocator", "truncate", "--option", "saturation=scale")
    fields = dict(line.split(maxsplit=1) for line in out.splitlines())
    assert code == 0 and fields["status"] == "scaled"
    assert fields["thrust"] == "[0.214286 0.357143 0.214286 -1]"  # Table 1, scaling column


def test_allocate_says_what_a_qpso_search_costs_before_it_runs(capsys):
    """A large --option iterations ran silently for hours: the budget is said first, on stderr."""
    options = ["--option", "iterations=7", "--option", "particles=5"]
    code, out, err = run(
        capsys, "allocate", "--allocator", "qpso", "--demand", "0.41", "0.35", "0.27", *options
    )
    assert code == 0 and "thrust" in out
    assert "QPSO, 5 particles x 7 iterations per call, 6 calls" in err
    code, out, err = run(capsys, "allocate", "--demand", "0.41", "0.35", "0.27")
    assert code == 0 and "QPSO" not in err


def test_allocate_reads_a_user_effectiveness_matrix(capsys, tmp_path):
    matrix = tmp_path / "two.csv"
    matrix.write_text("1,1,0\n0,0,1\n")
    code, out, _ = run(capsys, "allocate", "--demand", "0.5", "0.25", "--effectiveness", str(matrix))
    fields = dict(line.split(maxsplit=1) for line in out.splitlines())
    assert code == 0 and fields["thrust"] == "[0.25 0.25 0.25]"


def test_tables_prints_the_papers_numbers_next_to_ours_and_writes_csv(capsys, tmp_path):
    code, out, _ = run(capsys, "tables", "--out", str(tmp_path))
    assert code == 0
    assert "Table 1: tau = [0.41 0.35 0.27], W = diag(0.5 1 1 1)" in out
    assert "Table 2: tau = [0.4 0.3 0.2], W = diag(1 0.75 0.5 1)" in out
    for published in ("[0.2143 0.3571 0.2143 -1]", "[0.3836 0.2836 0.1836]", "[-0.0617 0.4182 0.252 -1]"):
        assert out.count(published) == 2  # the paper's column and ours, side by side
    linf_rows = [line for line in out.splitlines() if "| linf " in line and "| T " in line]
    assert len(linf_rows) == 2 and linf_rows[0].count("[0.8267 0.6933 0.5333 -0.8267]") == 2
    csv = pd.read_csv(tmp_path / "paper_tables.csv")
    assert len(csv) == 16 and set(csv["table"]) == {"Table 1", "Table 2"}


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["allocate", "--demand", "0.41", "0.35"], "demand must have shape (3,)"),
        (
            ["allocate", "--demand", "0.4", "0.3", "0.2", "--weights", "1.5", "1", "1", "1"],
            "weights must lie in [0, 1]",
        ),
        (["allocate", "--demand", "0.4", "0.3", "0.2", "--allocator", "nope"], "valid names: pinv"),
        (["allocate", "--demand", "0.4", "0.3", "0.2", "--option", "colour=red"], "does not take the option"),
        (["allocate", "--demand", "0.4", "0.3", "0.2", "--option", "colour"], "wants key=value"),
        (["allocate", "--demand", "0.4", "0.3", "0.2", "--effectiveness", "/no/such.csv"], "/no/such.csv"),
        (["allocate"], "required: --demand"),
        (["allocate", "--demand", "x"], "argument --demand: expected a number"),
        (["frobnicate"], "invalid choice"),
        (["bench", "--allocators", "nope", "--out", "/tmp/unused"], "unknown allocator 'nope'"),
        (["bench", "--cases", "nowhere/*", "--out", "/tmp/unused"], "no case id matches"),
        (["simulate", "spiral", "--out", "/tmp/unused"], "invalid choice: 'spiral'"),
        (["simulate", "circle", "--allocator", "nope", "--out", "/tmp/unused"], "unknown allocator 'nope'"),
        (["simulate", "circle", "--controller", "lqr", "--out", "/tmp/unused"], "invalid choice: 'lqr'"),
        (
            ["simulate", "circle", "--duration", "0", "--out", "/tmp/unused"],
            "argument --duration: expected a",
        ),
        (["simulate", "comparison", "--no-fa", "--out", "/tmp/unused"], "has no fault"),
        (["simulate", "circle"], "required: --out"),
        (["reproduce", "--jobs", "0", "--out", "/tmp/unused"], "argument --jobs: expected an integer >= 1"),
        (["bench", "--seed", "-1", "--out", "/tmp/unused"], "argument --seed: expected a non-negative"),
        (["simulate", "circle", "--compare", "--no-fa", "--out", "/tmp/unused"], "not allowed with argument"),
        (["allocate", "--demand", "-inf", "0.35", "0.27"], "demand contains NaN or infinity"),
        (["reproduce", "--out", "/proc/no-such-dir"], "--out /proc/no-such-dir: cannot write there"),
        (["simulate", "circle", "--out", "/proc/no-such-dir"], "--out /proc/no-such-dir: cannot write there"),
        (["bench", "--cases", "odin/table-1/*", "--out", "/proc/x"], "--out /proc/x: cannot write there"),
        (["list", "--frobnicate"], "unrecognized arguments"),
        (["describe", "nope"], "unknown allocator 'nope'"),
    ],
)
def test_bad_input_is_one_line_on_stderr_with_a_nonzero_exit_code(capsys, argv, message):
    code, out, err = run(capsys, *argv)
    assert code != 0
    assert out == ""
    assert len(err.strip().splitlines()) == 1 and message in err
    assert "Traceback" not in err and "Warning" not in err


def test_the_largest_float_demands_get_a_finite_direction_preserved_thrust(capsys):
    code, out, err = run(capsys, "allocate", "--demand", "1e308", "1e308", "-1e308")
    thrust = next(line for line in out.splitlines() if line.startswith("thrust"))
    assert code == 0 and "Warning" not in err and "inf" not in thrust and "nan" not in thrust
    assert "direction-preserved" in out and "feasible   False" in out


def test_an_empty_or_malformed_effectiveness_file_is_one_clear_line(capsys, tmp_path):
    empty, words = tmp_path / "empty.txt", tmp_path / "words.csv"
    empty.write_text("# nothing but a comment\n")
    words.write_text("1,x\n")
    for path, message in ((empty, "holds no numbers"), (words, "not a matrix of numbers")):
        code, out, err = run(capsys, "allocate", "--demand", "0.1", "--effectiveness", str(path))
        assert code == 1 and out == ""
        assert len(err.strip().splitlines()) == 1 and str(path) in err and message in err
        assert "Warning" not in err


def test_the_output_directory_is_checked_before_any_work(capsys, monkeypatch, tmp_path):
    from auv_alloc import experiments, runs
    from benchmarks import runner

    def no_work(*args, **kwargs):
        raise AssertionError("work started before --out was checked")

    monkeypatch.setattr(experiments, "reproduce", no_work)
    monkeypatch.setattr(runs, "simulate_runs", no_work)
    monkeypatch.setattr(runner, "run", no_work)
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    for argv in (
        ["reproduce", "--out", str(blocker / "sub")],
        ["simulate", "circle", "--out", str(blocker)],
        ["bench", "--cases", "odin/table-1/*", "--out", str(blocker)],
    ):
        code, _, err = run(capsys, *argv)
        assert code == 2 and "--out" in err, err


def test_bench_rejects_bad_jobs_before_creating_anything(capsys, tmp_path):
    code, _, err = run(capsys, "bench", "--jobs", "0", "--out", str(tmp_path / "results"))
    assert code == 2 and "--jobs" in err
    assert not (tmp_path / "results").exists()


def test_help_is_whole_and_names_every_subcommand(capsys):
    with pytest.raises(SystemExit) as exit_:
        cli.main(["--help"])
    out = capsys.readouterr().out
    assert exit_.value.code == 0
    description = out.split("\n\n")[1]
    assert description.rstrip().endswith(".")
    assert all(re.search(rf"^\s+{name}\s", out, re.MULTILINE) for name in cli.SUBCOMMANDS)


def test_help_and_list_import_nothing_heavy():
    import subprocess
    import sys

    probe = (
        "import sys, contextlib, io\n"
        "from auv_alloc import cli\n"
        "with contextlib.redirect_stdout(io.StringIO()), contextlib.suppress(SystemExit):\n"
        "    cli.main(sys.argv[1:])\n"
        "heavy = ('numpy', 'pandas', 'matplotlib', 'closedloop', 'scipy')\n"
        "print(sorted(m for m in heavy if m in sys.modules))"
    )
    loaded = {
        command: subprocess.run(
            [sys.executable, "-c", probe, command], capture_output=True, text=True, check=True
        ).stdout.strip()
        for command in ("--help", "list")
    }
    assert loaded["--help"] == "[]"
    assert "closedloop" not in loaded["list"] and "matplotlib" not in loaded["list"]


def test_describe_shows_the_options_and_their_defaults(capsys):
    import qpso

    code, out, _ = run(capsys, "describe", "qpso")
    assert code == 0 and out.startswith("qpso: ")
    options = dict(line.strip().split(" = ") for line in out.splitlines() if " = " in line)
    assert options["particles"] == str(qpso.QpsoOptions().particles)
    assert options["parametrisation"] == "'null-space'" and "effectiveness" not in options
    code, out, _ = run(capsys, "list", "--options")
    assert code == 0 and "options: base='wpinv', saturation='truncate'" in out  # truncate's registry entry


def test_debug_shows_the_exception_instead(capsys):
    with pytest.raises(allocators.ShapeError):
        cli.main(["allocate", "--demand", "0.41", "0.35", "--debug"])


def test_bench_writes_results_summary_and_plots_and_resumes(capsys, tmp_path):
    argv = [
        "bench",
        "--allocators",
        "linf",
        "truncate",
        "--cases",
        "odin/table-1/*",
        "--jobs",
        "1",
        "--out",
        str(tmp_path),
    ]
    code, out, _ = run(capsys, *argv)
    assert code == 0 and "2 chunks computed, 0 reused" in out
    for name in ("results.csv", "summary.csv", "summary_by_kind.csv", "summary.md"):
        assert (tmp_path / name).is_file()
    assert sorted(p.name for p in (tmp_path / "plots").iterdir()) == [
        "attainable_slice.png",
        "error_vs_runtime.png",
        "runtime.png",
    ]
    summary = pd.read_csv(tmp_path / "summary.csv").set_index("allocator")
    assert summary.loc["linf", "success_rate"] == 1.0 and summary.loc["truncate", "success_rate"] < 1.0
    summary_md = (tmp_path / "summary.md").read_text()
    assert summary_md.startswith("| allocator") and "| time_sgm [µs] |" in summary_md
    assert "_us " not in summary_md and "_us " not in out  # units for readers, not column identifiers

    code, out, _ = run(capsys, *argv, "--resume", "--no-plots")
    assert code == 0 and "0 chunks computed, 2 reused" in out


def test_a_new_subcommand_is_one_registered_function(capsys, monkeypatch):
    monkeypatch.setattr(cli, "SUBCOMMANDS", dict(cli.SUBCOMMANDS))

    def arguments(parser: argparse.ArgumentParser) -> None:
        parser.add_argument("--times", type=int, default=1)

    @cli.subcommand("echo", "print hello", arguments)
    def echo(args: argparse.Namespace) -> int:
        print("hello " * args.times)
        return 0

    code, out, _ = run(capsys, "echo", "--times", "2")
    assert code == 0 and out.split() == ["hello", "hello"]


def test_simulate_writes_both_runs_of_the_circle_their_metrics_and_figs_9_to_11(capsys, tmp_path):
    argv = ["simulate", "circle", "--allocator", "linf", "--duration", "3", "--out", str(tmp_path)]
    code, out, err = run(capsys, *argv)
    assert code == 0
    assert "closed-loop runs" in err and "2/2" in err  # the progress bar, on stderr
    assert "\r" not in out and "closed-loop runs" not in out
    table_rows = [line.split("|")[1].strip() for line in out.splitlines() if line.startswith("| with")]
    assert table_rows == ["with FA (linf)", "without FA (pinv)"]
    header = [cell.strip() for cell in out.splitlines()[0].split("|")]
    assert "RMS position error, last 3 s [m]" in header
    delivered = header.index("demand not delivered, all 3 s [% of steps]")
    # without FA thruster 1 is dead from t = 0 and pinv still commands it: no step gets its demand
    blind = next(line for line in out.splitlines() if line.startswith("| without FA"))
    assert blind.split("|")[delivered].strip() == "100"
    names = sorted(path.name for path in tmp_path.iterdir())
    assert names == [
        "fig09_circle_tracking.png",
        "fig10_circle_errors.png",
        "fig11_circle_thrusts.png",
        "metrics.csv",
        "with-fa-linf.csv",
        "without-fa-pinv.csv",
    ]
    assert all(f"wrote {tmp_path / name}" in out for name in names)
    assert len(pd.read_csv(tmp_path / "without-fa-pinv.csv")) == 300  # 3 s at dt = 0.01 s
    metrics = pd.read_csv(tmp_path / "metrics.csv")
    assert metrics["fault_knowledge"].tolist() == ["true", "none"]


def test_simulate_comparison_with_one_controller_draws_fig_15(capsys, tmp_path):
    argv = ["simulate", "comparison", "--controller", "adaptive", "--duration", "1", "--out", str(tmp_path)]
    code, _, _ = run(capsys, *argv)
    assert code == 0
    assert sorted(path.name for path in tmp_path.iterdir()) == [
        "adaptive.csv",
        "fig15_comparison.png",
        "metrics.csv",
    ]


def test_reproduce_lists_every_file_it_wrote_and_the_time(quick_reproduction):
    out, code, printed = quick_reproduction
    assert code == 0
    listed = [line.removeprefix("wrote ") for line in printed.splitlines() if line.startswith("wrote ")]
    on_disk = sorted(str(path) for path in out.rglob("*") if path.is_file())
    assert sorted(listed) == on_disk and listed[-1] == str(out / "index.md")
    summary = rf"^{len(listed)} files in \d+\.\d s; start at {re.escape(str(out / 'index.md'))}$"
    assert re.search(summary, printed, re.MULTILINE)


#: ``auv-alloc reproduce --quick --no-plots`` in a fresh interpreter where matplotlib cannot be imported,
#: its runs shortened further (a test's budget); prints the modules of matplotlib that got imported.
WITHOUT_MATPLOTLIB = """
import sys

class Blocked:
    def find_spec(self, name, path=None, target=None):
        if name.partition(".")[0] == "matplotlib":
            raise ImportError("matplotlib is blocked by the test")

sys.meta_path.insert(0, Blocked())
from auv_alloc import cli

cli.QUICK_DURATION = 0.5
code = cli.main(["reproduce", "--quick", "--no-plots", "--jobs", "1", "--out", sys.argv[1]])
print("exit", code, "matplotlib modules", sorted(m for m in sys.modules if m.startswith("matplotlib")))
"""


def test_reproduce_no_plots_writes_every_file_but_the_figures_without_importing_matplotlib(tmp_path):
    import subprocess
    import sys

    out = tmp_path / "r"
    done = subprocess.run(
        [sys.executable, "-c", WITHOUT_MATPLOTLIB, str(out)], capture_output=True, text=True, timeout=900
    )
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.splitlines()[-1] == "exit 0 matplotlib modules []"
    written = sorted(path.relative_to(out).as_posix() for path in out.rglob("*") if path.is_file())
    assert not [name for name in written if name.endswith(".png")]
    expected = [
        "tables/paper_tables.md",
        "closedloop/circle/metrics.csv",
        "closedloop/sinusoid/metrics.csv",
        "closedloop/comparison/metrics.csv",
        "bench/results.csv",
        "bench/summary.md",
        "claims/claims.csv",
        "bluerov2-heavy/study.csv",
        "bluerov2-heavy/helix/metrics.csv",
        "index.md",
    ]
    assert set(expected) <= set(written)
    index = (out / "index.md").read_text()
    assert "![" not in index and "no figures (--no-plots)" in index
    listed = [line.removeprefix("wrote ") for line in done.stdout.splitlines() if line.startswith("wrote ")]
    assert sorted(Path(line).relative_to(out).as_posix() for line in listed) == written


def test_without_matplotlib_reproduce_with_figures_fails_before_any_work_naming_the_extra(tmp_path):
    import subprocess
    import sys

    script = WITHOUT_MATPLOTLIB.replace('"--no-plots", ', "")
    done = subprocess.run(
        [sys.executable, "-c", script, str(tmp_path / "r")], capture_output=True, text=True, timeout=300
    )
    assert done.stdout.splitlines()[-1].startswith("exit 1 ")
    assert "pip install 'auv-allocation[plots]'" in done.stderr
    assert sorted(path.name for path in (tmp_path / "r").iterdir()) == []


def test_python_m_auv_alloc_and_the_console_script_are_the_same_main():
    import importlib
    import subprocess
    import sys
    import tomllib
    from pathlib import Path

    project = tomllib.loads((Path(__file__).resolve().parents[1] / "pyproject.toml").read_text())["project"]
    module, _, function = project["scripts"]["auv-alloc"].partition(":")
    assert getattr(importlib.import_module(module), function) is cli.main
    shown = subprocess.run(
        [sys.executable, "-m", "auv_alloc", "--version"], capture_output=True, text=True, check=True
    ).stdout
    assert shown.split()[0] == "auv-alloc" and shown.split()[1] in (project["version"], "0+unknown")


@pytest.mark.parametrize("command", ["allocate", "bench"])
def test_help_documents_the_effectiveness_file_format(capsys, command):
    with pytest.raises(SystemExit):
        cli.main([command, "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert all(word in text for word in (".npy", ".csv", "comma-separated", "whitespace-separated"))


# -- 6 DOF: the BlueROV2 Heavy --------------------------------------------------------------------------


def test_simulate_a_6_dof_scenario_writes_its_runs_metrics_and_figures(capsys, tmp_path):
    argv = ["simulate", "helix", "--vehicle", "bluerov2-heavy", "--duration", "2", "--out", str(tmp_path)]
    code, out, err = run(capsys, *argv)
    assert code == 0, err
    assert "closed-loop runs" in err and "2/2" in err
    rows = [line.split("|")[1].strip() for line in out.splitlines() if line.startswith("| with")]
    assert rows == ["with FA (linf)", "without FA (pinv)"]
    assert "max roll / pitch / yaw [deg]" in out.splitlines()[0]
    names = sorted(path.name for path in tmp_path.iterdir())
    assert names == [
        "delivered_thrust.png",
        "metrics.csv",
        "pose_errors.png",
        "thrust_bounds.png",
        "track_views.png",
        "with-fa-linf.csv",
        "without-fa-pinv.csv",
    ]
    assert all(f"wrote {tmp_path / name}" in out for name in names)
    run_csv = pd.read_csv(tmp_path / "with-fa-linf.csv")
    assert len(run_csv) == 200 and {"z", "phi", "delivered_8"} <= set(run_csv.columns)
    assert pd.read_csv(tmp_path / "metrics.csv")["rate_box"].tolist() == [False, False]


def test_simulate_with_the_rate_box_and_a_healthy_twin(capsys, tmp_path):
    code, _, err = run(
        capsys, "simulate", "station-keeping-healthy", "--rate-box", "--duration", "1", "--out", str(tmp_path)
    )
    assert code == 0, err
    assert sorted(p.name for p in tmp_path.glob("*.csv")) == [
        "cascaded-rate-box.csv",
        "metrics.csv",
        "pid-rate-box.csv",
    ]
    assert pd.read_csv(tmp_path / "metrics.csv")["rate_box"].tolist() == [True, True]


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (
            ["simulate", "circle", "--vehicle", "bluerov2-heavy", "--out", "/tmp/unused"],
            "is a 3-DOF scenario for 4 thrusters; vehicle 'bluerov2-heavy' has 6 DOF",
        ),
        (["simulate", "helix", "--vehicle", "odin", "--out", "/tmp/unused"], "vehicle 'odin' has 3 DOF"),
        (
            ["simulate", "helix", "--vehicle", "nautilus", "--out", "/tmp/unused"],
            "--vehicle nautilus: neither a vehicle name (odin, bluerov2-heavy",
        ),
        (["simulate", "helix", "--controller", "adaptive", "--out", "/tmp/unused"], "unknown controller"),
        (["simulate", "helix-healthy", "--no-fa", "--out", "/tmp/unused"], "has no fault"),
        (["simulate", "helix", "--out", "/proc/no-such-dir"], "--out /proc/no-such-dir: cannot write there"),
    ],
)
def test_bad_6_dof_requests_are_one_line_before_any_work(capsys, argv, message):
    code, out, err = run(capsys, *argv)
    assert code != 0 and out == ""
    assert len(err.strip().splitlines()) == 1 and message in err, err


def test_an_npz_archive_named_npy_is_one_clear_line(capsys, tmp_path):
    import numpy as np

    archive = tmp_path / "layout.npy"
    with open(archive, "wb") as stream:
        np.savez(stream, effectiveness=np.eye(3, 4))
    assert cli.main(["allocate", "--demand", "0.1", "0.1", "0.1", "--effectiveness", str(archive)]) == 1
    error = capsys.readouterr().err
    assert "layout.npy: an .npz archive (of effectiveness), not one .npy array" in error


# -- an own vehicle: --vehicle NAME|FILE, --bounds, vehicle show ------------------------------------------

EXAMPLES = Path(__file__).resolve().parents[1] / "examples" / "vehicles"
HEAVY_FILE = str(EXAMPLES / "bluerov2-heavy.toml")
EIGHT_FILE = str(EXAMPLES / "six-dof-eight.toml")


def fields_of(out: str) -> dict[str, str]:
    return dict(line.split(maxsplit=1) for line in out.splitlines() if line.strip())


def test_vehicle_show_prints_b_s_shape_bounds_and_the_facet_count_qhull_finds(capsys):
    from scipy.spatial import ConvexHull

    from plant import vehicles

    code, out, err = run(capsys, "vehicle", "show", HEAVY_FILE)
    assert code == 0, err
    assert "B          (6, 8), rows normalised as Eq. 12:" in out
    assert "simulatable (rigid body); 6 DOF (X, Y, Z, K, M, N) x 8 thrusters" in out
    assert "lower [-0.781 -0.781" in out
    # oracle: qhull's hull of the 2^8 corner images B c, its triangulated facets merged by hyperplane
    heavy = vehicles.get("bluerov2-heavy")
    lower, upper = heavy.bounds
    corners = np.array(list(itertools.product(*zip(lower, upper, strict=True))))
    hull = ConvexHull(corners @ heavy.effectiveness.T)
    planes = np.unique(np.round(hull.equations, 9), axis=0).shape[0]
    assert f"facets     {planes} (attainable set, healthy)" in out
    # the margin along +Z: four vertical thrusters pushing 1 each give 4 * 0.25 = 1, along -Z 0.781
    z_row = next(line for line in out.splitlines() if line.startswith("| Z "))
    assert [cell.strip() for cell in z_row.split("|")[2:4]] == ["1", "0.781"]


def test_vehicle_show_says_allocation_only_without_a_rigid_body(capsys):
    code, out, _ = run(capsys, "vehicle", "show", EIGHT_FILE)
    assert code == 0 and "allocation only (no [rigid_body])" in out and "B          (6, 8)" in out


def test_allocate_on_the_heavy_s_file_answers_as_the_built_in_heavy(capsys):
    demand = ["--demand", "0.2", "-0.1", "0.3", "0", "0.05", "0.1"]
    answers = []
    for vehicle in ("bluerov2-heavy", HEAVY_FILE):
        code, out, err = run(capsys, "allocate", "--vehicle", vehicle, *demand)
        assert code == 0, err
        answers.append(fields_of(out))
    built_in, from_file = answers
    assert built_in["status"] == from_file["status"] == "optimal"
    for key in ("thrust", "achieved"):  # printed to 6 digits; the two B differ by round-off (1e-17)
        mine, theirs = (np.array(a[key].strip("[]").split(), dtype=float) for a in answers)
        np.testing.assert_allclose(mine, theirs, rtol=1e-5, atol=1e-12)


def test_allocate_honours_bounds_as_the_lp_oracle(capsys):
    from scipy.optimize import linprog

    from allocators import ODIN_EFFECTIVENESS

    demand = np.array([0.2, 0.15, 0.1])
    code, out, err = run(capsys, "allocate", "--demand", *map(str, demand), "--bounds", "-0.5", "1")
    assert code == 0, err
    assert fields_of(out)["status"] == "optimal"
    thrust = np.array(fields_of(out)["thrust"].strip("[]").split(), dtype=float)
    # oracle: HiGHS, min t s.t. B T = tau, -0.5 t <= T <= t
    n = 4
    lp = linprog(
        np.r_[np.zeros(n), 1.0],
        A_ub=np.block([[np.eye(n), -np.ones((n, 1))], [-np.eye(n), -0.5 * np.ones((n, 1))]]),
        b_ub=np.zeros(2 * n),
        A_eq=np.c_[ODIN_EFFECTIVENESS, np.zeros(3)],
        b_eq=demand,
        bounds=[(None, None)] * n + [(0, None)],
    )
    assert np.max(np.maximum(thrust, -2 * thrust)) == pytest.approx(lp.x[-1], abs=2e-6)  # 6 digits printed
    assert thrust.min() >= -0.5 - 1e-6


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (
            ["allocate", "--demand", "0.1", "--vehicle", "nautilus"],
            "--vehicle nautilus: neither a vehicle name",
        ),
        (["allocate", "--demand", "0.1", "0", "0", "--bounds", "0.5", "1"], "--bounds: "),
        (["allocate", "--demand", "0.1", "0", "0", "--bounds", "-1,-1", "1"], "--bounds: lower"),
        (
            ["allocate", "--demand", "0.1", "0", "0", "--bounds", "x", "1"],
            "argument --bounds: expected a number",
        ),
        (
            ["allocate", "--demand", "0.1", "0", "0", "--allocator", "hybrid", "--option", "iterations=1e8"],
            "--option iterations=1e8: iterations takes an integer (default 100)",
        ),
        (
            ["allocate", "--demand", "0.1", "0", "0", "--option", "colour=red"],
            "valid options: bounds, tolerance",
        ),
        (["allocate", "--demand", "0.1", "--effectiveness", HEAVY_FILE], "pass it as --vehicle FILE"),
        (
            ["allocate", "--demand", "0.1", "--effectiveness", HEAVY_FILE, "--vehicle", "odin"],
            "not allowed with argument",
        ),
        (["simulate", "helix", "--vehicle", EIGHT_FILE, "--out", "/tmp/unused"], "allocation only"),
        (["simulate", "helix", "--conditions", "moon", "--out", "/tmp/unused"], "argument --conditions"),
        (["simulate", "helix", "--fault-knowledge", "psychic", "--out", "/tmp/unused"], "--fault-knowledge"),
        (["simulate", "helix", "--seed", "-2", "--out", "/tmp/unused"], "argument --seed"),
        (["bench", "--vehicle", "/no/such.toml", "--out", "/tmp/unused"], "--vehicle /no/such.toml: neither"),
        (["vehicle", "show", "nautilus"], "--vehicle nautilus: neither a vehicle name"),
        (["vehicle", "frobnicate", "odin"], "invalid choice: 'frobnicate'"),
        (
            ["export", "--vehicle", "ardusub-vectored", "--format", "px4-params", "--out", "/tmp/u"],
            "factor tables",
        ),
    ],
)
def test_a_bad_vehicle_option_is_one_line_naming_it(capsys, argv, message):
    code, out, err = run(capsys, *argv)
    assert code != 0 and out == ""
    assert len(err.strip().splitlines()) == 1 and message in err, err
    assert "Traceback" not in err


def test_a_vehicle_file_with_a_bad_key_names_the_file_and_the_key(capsys, tmp_path):
    broken = tmp_path / "broken.toml"
    broken.write_text(Path(EIGHT_FILE).read_text().replace("time_constant", "time_konstant", 1))
    code, _, err = run(capsys, "vehicle", "show", str(broken))
    assert code == 2
    assert f"--vehicle {broken}: unknown key thruster_model.time_konstant; valid keys: dynamics," in err


def test_the_vehicle_file_round_trips_through_the_cli(capsys, tmp_path):
    from plant import vehicle_file, vehicles

    written = tmp_path / "copy.toml"
    written.write_text(vehicle_file.dumps(vehicles.get("bluerov2-heavy"), name="heavy-copy"))
    shown = []
    for source in ("bluerov2-heavy", str(written)):
        code, out, _ = run(capsys, "vehicle", "show", source)
        assert code == 0
        shown.append(out.split("force ", 1)[1])  # the name and source differ, the rest must not
    assert shown[0] == shown[1]


def test_bench_takes_a_vehicle_file_with_its_bounds_and_gauges_cases_by_lp(capsys, tmp_path):
    from scipy.optimize import linprog

    from plant import vehicle_file

    argv = ["bench", "--vehicle", EIGHT_FILE, "--allocators", "linf", "pinv", "--cases", "my-eight/dead-3/*"]
    code, out, err = run(capsys, *argv, "--jobs", "1", "--no-plots", "--out", str(tmp_path))
    assert code == 0, err
    assert "building cases" in err and "(building the cases and allocating them)" in out
    rows = pd.read_csv(tmp_path / "results.csv")
    assert set(rows["layout"]) == {"my-eight"} and set(rows["allocator"]) == {"linf", "pinv"}
    thrust = rows[[f"thrust_{i}" for i in range(1, 9)]].to_numpy()
    assert thrust.min() >= -0.75 - 1e-9 and thrust.max() <= 1.0 + 1e-9  # the file's bounds, not -1
    b = vehicle_file.load(EIGHT_FILE).effectiveness * np.array([1, 1, 0, 1, 1, 1, 1, 1.0])
    for _, case in rows[rows["allocator"] == "linf"].head(12).iterrows():
        demand = case[[f"demand_{j}" for j in range(1, 7)]].to_numpy(dtype=float)
        lp = linprog(  # oracle: min t s.t. B W T = tau, -0.75 t <= T <= t
            np.r_[np.zeros(8), 1.0],
            A_ub=np.block([[np.eye(8), -np.ones((8, 1))], [-np.eye(8), -0.75 * np.ones((8, 1))]]),
            b_ub=np.zeros(16),
            A_eq=np.c_[b, np.zeros(6)],
            b_eq=demand,
            bounds=[(None, None)] * 8 + [(0, None)],
        )
        assert case["linf_optimum"] == pytest.approx(lp.x[-1], rel=1e-7, abs=1e-9), case["case_id"]


def test_bench_on_an_own_vehicle_by_default_runs_its_own_case_set_and_draws_its_figures(capsys, tmp_path):
    argv = ["bench", "--vehicle", EIGHT_FILE, "--allocators", "linf", "pinv", "qpso-1d", "--jobs", "1"]
    code, _, err = run(capsys, *argv, "--out", str(tmp_path))
    assert code == 0, err
    # qpso-1d needs a 1-D null space; the 6 x 8 layout has a 2-D one: left out with a note, not 260 errors
    note = "auv-alloc bench: skipping qpso-1d: cannot be built on my-eight: qpso-1d (Eq. 23) needs a 1-D"
    assert note in err
    rows = pd.read_csv(tmp_path / "results.csv")
    assert set(rows["layout"]) == {"my-eight"} and set(rows["allocator"]) == {"linf", "pinv"}
    faults = 1 + 8 + 4  # healthy, each of the 8 thrusters dead, 4 random partial faults
    per_fault = cli.OWN_CASES["random_demands"] + 2 * cli.OWN_CASES["boundary"]
    assert len(rows) == 2 * faults * per_fault and set(rows["kind"]) == {"random", "boundary", "beyond"}
    assert sorted(path.name for path in (tmp_path / "plots" / "my-eight").iterdir()) == [
        "attainable_slice.png",
        "error_vs_runtime.png",
        "runtime.png",
    ]
    assert not (tmp_path / "plots" / "runtime.png").exists()  # no Odin rows, no Odin figures


def test_bench_adds_odin_s_cases_when_odin_is_named_next_to_an_own_vehicle(capsys, tmp_path):
    argv = ["bench", "--vehicle", "odin", EIGHT_FILE, "--allocators", "linf", "--jobs", "1", "--no-plots"]
    code, _, err = run(capsys, *argv, "--out", str(tmp_path))
    assert code == 0, err
    rows = pd.read_csv(tmp_path / "results.csv")
    assert set(rows["layout"]) == {"odin", "my-eight"}
    assert "grid" in set(rows.loc[rows["layout"] == "odin", "kind"])  # Odin's recipe, its grid included
    assert "grid" not in set(rows.loc[rows["layout"] == "my-eight", "kind"])


def test_the_attainable_slice_of_an_own_layout_is_drawn_under_its_bounds():
    from benchmarks import plots
    from plant import vehicle_file

    eight = vehicle_file.load(EIGHT_FILE)
    figure = plots.draw_attainable_slice(
        ["linf"], weights=np.ones(8), effectiveness=eight.effectiveness, bounds=eight.bounds, demands=4
    )
    boundary = figure.axes[0].lines[0].get_xydata()
    # by hand: the four horizontal thrusters give 0.25 of surge each, at +1 forward and -0.75 in reverse
    assert boundary[:, 0].max() == pytest.approx(1.0, abs=1e-9)
    assert boundary[:, 0].min() == pytest.approx(-0.75, abs=1e-9)


def test_bench_skips_an_allocator_whose_backend_is_missing_with_a_note(capsys, tmp_path, monkeypatch):
    import allocators as registry

    real = registry.create

    def create(name, *args, **kwargs):
        if name == "qp":
            raise ImportError("qp needs cvxpy, the optional 'qp' extra")
        return real(name, *args, **kwargs)

    monkeypatch.setattr(registry, "create", create)
    argv = ["bench", "--allocators", "linf", "qp", "--cases", "odin/table-1/*", "--jobs", "1", "--no-plots"]
    code, _, err = run(capsys, *argv, "--out", str(tmp_path))
    assert code == 0, err
    assert "auv-alloc bench: skipping qp: qp needs cvxpy, the optional 'qp' extra" in err
    assert set(pd.read_csv(tmp_path / "results.csv")["allocator"]) == {"linf"}


def test_simulate_on_the_heavy_s_file_matches_the_built_in_heavy_with_conditions_and_seed(capsys, tmp_path):
    metrics = []
    for vehicle in ("bluerov2-heavy", HEAVY_FILE):
        argv = ["simulate", "helix", "--vehicle", vehicle, "--duration", "0.5", "--conditions", "lab-tank"]
        out_dir = tmp_path / Path(vehicle).stem
        argv += ["--seed", "3", "--fault-knowledge", "estimated", "--jobs", "1", "--out", str(out_dir)]
        code, _, err = run(capsys, *argv)
        assert code == 0, err
        table = pd.read_csv(out_dir / "metrics.csv")
        metrics.append(table)
    first, second = metrics
    assert set(first["seed"]) == {3} and set(first["sensing"]) == {"lab-tank"}
    numeric = first.select_dtypes("number").columns.drop("wall_time_s")
    pd.testing.assert_frame_equal(first[numeric], second[numeric], rtol=1e-9)


def test_simulate_no_plots_writes_no_figures(capsys, tmp_path):
    argv = ["simulate", "helix", "--vehicle", HEAVY_FILE, "--duration", "0.5", "--no-fa", "--jobs", "1"]
    code, _, err = run(capsys, *argv, "--no-plots", "--out", str(tmp_path))
    assert code == 0, err
    assert sorted(path.suffix for path in tmp_path.iterdir()) == [".csv", ".csv"]


def test_simulate_help_names_each_vehicle_s_compared_allocators(capsys):
    from auv_alloc import experiments

    with pytest.raises(SystemExit):
        cli.main(["simulate", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    for study in experiments.STUDIES.values():
        assert ", ".join(study.accommodating) in text


def test_an_outcome_prints_its_name():
    assert str(allocators.Outcome.OPTIMAL) == "Outcome.OPTIMAL"
    assert f"{allocators.Outcome.SCALED}" == "Outcome.SCALED"
