"""Mutation testing with mutmut, one module at a time, each against only the tests that cover it.

    python .ci/mutation.py allocators/pseudo_inverse.py [--jobs 2]
    python .ci/mutation.py plant/rigid_body.py --only 'plant.rigid_body.x__six__mutmut_*'
    python .ci/mutation.py --list

Not part of CI (it is CPU-heavy: one test run per mutant). For each module it copies the checkout's
tracked files into a scratch directory (so runs of different modules never share mutmut's ``mutants/``
folder, and the checkout stays clean), writes mutmut's ``[mutmut]`` section there with the module as the
only source to mutate and :data:`MODULES`' tests as the test selection, runs ``mutmut run`` and prints
``mutmut results`` (the surviving mutants). mutmut also runs, per mutant, only the tests that executed
the mutated function in its first, statistics-gathering run.

Equivalent mutants (no test can kill them: the program's behaviour does not change) are listed in
:data:`EQUIVALENT` with the reason, so that the kill rate is counted over the others.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: The packages copied beside the mutated module (it imports them, the tests import them).
PACKAGES: tuple[str, ...] = (
    "allocators",
    "qpso",
    "plant",
    "controllers",
    "estimation",
    "closedloop",
    "benchmarks",
    "auv_alloc",
)
#: Module -> the pytest arguments selecting the fast tests that pin it down (files, node ids, ``--deselect``):
#: mutmut runs them once per mutant, so a slow test that adds nothing is left out.
MODULES: dict[str, tuple[str, ...]] = {
    "allocators/pseudo_inverse.py": ("tests/test_pseudo_inverse.py", "tests/test_paper_tables.py"),
    "qpso/swarm.py": ("tests/test_qpso.py",),
    "allocators/exact.py": (  # the 2000-case LP agreement runs in its 48-case form here
        "tests/test_exact.py",
        "--deselect=tests/test_exact.py::test_map_agrees_with_independent_lp_on_random_faults_bounds_and_demands",
        "--deselect=tests/test_exact.py::test_degenerate_faces_give_the_lexicographic_minimax_thrust",
    ),
    "plant/rigid_body.py": (
        "tests/test_rigid_body.py",
        "tests/test_vehicles.py",
        "tests/test_controllers_ndof.py::test_inverse_kinematics_and_its_rate",
        "tests/test_navigation.py::test_the_casadi_jacobian_of_the_heavy_matches_central_differences",
    ),
    "plant/thruster_dynamics.py": (
        "tests/test_thruster_dynamics.py",
        "--deselect=tests/test_thruster_dynamics.py::"
        "test_in_the_closed_loop_each_rows_delivered_thrust_already_answers_that_rows_command",
    ),
}
#: Mutants that change nothing observable, by mutmut name, with the reason (judged by reading each diff).
_PROMOTED = "integer bounds are promoted to float by the first arithmetic, low + (high - low) U: same results"
EQUIVALENT: dict[str, str] = {
    **dict.fromkeys(
        [f"qpso.swarm.x_minimize__mutmut_{n}" for n in (3, 5, 7, 9)]
        + [f"qpso.swarm.x_minimize_many__mutmut_{n}" for n in (19, 21, 24, 26)],
        _PROMOTED,
    ),
    "qpso.swarm.x__swarm__mutmut_40": "stopped as a str array: both labels have 10 characters, same values",
    "qpso.swarm.x__swarm__mutmut_43": "stopped as a str array: both labels have 10 characters, same values",
    "qpso.swarm.x__swarm__mutmut_48": "idle counts as floats: the same comparisons with the integer window",
    "qpso.swarm.x__swarm__mutmut_50": "idle counts as floats: the same comparisons with the integer window",
    "qpso.swarm.x__swarm__mutmut_99": "coin > 0.5 vs >= 0.5 differ only where U(0, 1) draws exactly 0.5",
    "qpso.swarm.x__evaluate__mutmut_3": "np.where(isnan(v), inf, v) makes the values float whatever v was",
    "qpso.swarm.x__evaluate__mutmut_5": "np.where(isnan(v), inf, v) makes the values float whatever v was",
    **dict.fromkeys(
        [f"allocators.pseudo_inverse.x_thrust_map__mutmut_{n}" for n in (3, 5)],
        "an integer B is promoted to float by pinv and by the products with the weights: same maps",
    ),
    "allocators.pseudo_inverse.x_thrust_map__mutmut_41": "reshape takes -2 as the unknown size, like -1",
    "allocators.pseudo_inverse.x_thrust_map__mutmut_69": "2 W^-1 cancels in Eq. 17's (B 2W^-1 B^T)^-1",
    "allocators.pseudo_inverse.x_inverse_map__mutmut_13": "shape[0] == shape[1] already holds there",
    **dict.fromkeys(
        [f"allocators.pseudo_inverse.xǁPseudoInversePlanǁraw_thrust__mutmut_{n}" for n in (2, 4)],
        "the product with the float map makes any demand float: same thrust",
    ),
    **dict.fromkeys(
        [f"allocators.pseudo_inverse.xǁPseudoInversePlanǁ_solve__mutmut_{n}" for n in (32, 33)],
        "round-off <= 1e-12 beyond a bound is clipped by the safety net (BOUND_SLACK)",
    ),
    **dict.fromkeys(
        [f"plant.thruster_dynamics.x_respond__mutmut_{n}" for n in (8, 10)],
        "the previous thrust only meets the float lag factor or the float rate step: float either way",
    ),
    "plant.thruster_dynamics.x_respond__mutmut_15": "a dead band of 0 zeroes |T_c| < 0, i.e. nothing",
    **dict.fromkeys(
        [f"plant.rigid_body.x__coriolis__mutmut_{n}" for n in (2, 4)],
        "_cross reads entries 0-2 only: a fourth entry in a or v1 is never read",
    ),
    **dict.fromkeys(
        [f"plant.rigid_body.x__coriolis__mutmut_{n}" for n in (10, 13, 22)]
        + [f"plant.rigid_body.x__relative_net__mutmut_{n}" for n in (24, 27, 43)],
        "zip's strict only matters for unequal lengths; both lists have 3 (6) entries by construction",
    ),
    "plant.rigid_body.x__relative_net__mutmut_3": "[:4] of the 3-entry current: the loop reads 0-2 only",
    "plant.rigid_body.x__relative_net__mutmut_51": "a 7th default reference speed is never read (DOFs 0-5)",
    "plant.rigid_body.x_check_pitch__mutmut_3": (
        "< vs <= 1e-6: no double theta near +-90 deg gives |cos| == 1e-6"
    ),
    **dict.fromkeys(
        [f"plant.rigid_body.x_rhs__mutmut_{n}" for n in (3, 5, 10, 12)],
        "numbers without dtype=float: ints meet float coefficients in every term, same floats out",
    ),
    **dict.fromkeys(
        [f"plant.rigid_body.x_casadi_rhs__mutmut_{n}" for n in (7, 8, 15, 16)],
        "an SX symbol's display name; the Function's input names (state, tau) are set apart",
    ),
    **dict.fromkeys(
        [
            f"plant.rigid_body.x_{function}__mutmut_4"
            for function in ("kinematics", "inverse_kinematics", "inverse_kinematics_rate")
        ],
        "eta[3:7] of a 6-entry eta is eta[3:6]",
    ),
    "plant.rigid_body.x_inverse_kinematics_rate__mutmut_22": "eta' only meets the float T^-1: same floats",
    **dict.fromkeys(
        [f"plant.rigid_body.x_coriolis_matrix__mutmut_{n}" for n in (3, 5)],
        "nu only meets the float mass matrix in products: same floats",
    ),
    **dict.fromkeys(
        [f"plant.thruster_dynamics.x_deliver__mutmut_{n}" for n in (26, 28)],
        "the product with the float thrust makes any numeric weights float: same delivered thrust",
    ),
    **dict.fromkeys(
        [f"allocators.exact.x_direction_preserving__mutmut_{n}" for n in (3, 5)]
        + [f"allocators.exact.x__as_rows__mutmut_{n}" for n in (3, 5)],
        "numbers without dtype=float: the first division or product by float bounds or maps makes them float",
    ),
    **dict.fromkeys(
        [f"allocators.exact.x_direction_preserving__mutmut_{n}" for n in (8, 10, 19)],
        "u's initial (0, 1 or none for m >= 1) is absorbed by the max(u, 1) that follows",
    ),
    "allocators.exact.x_direction_preserving__mutmut_21": "1-D T through the 2-D branch: same T / max(u, 1)",
    **dict.fromkeys(
        [f"allocators.exact.xǁ_Reducedǁoff_range__mutmut_{n}" for n in (4, 6)],
        "float zeros instead of False: np.where reads them as False alike",
    ),
    "allocators.exact.xǁAttainableǁgauge__mutmut_11": "rank 0: off_range then sets every nonzero row to inf",
    **dict.fromkeys(
        [f"allocators.exact.xǁAttainableǁvertices__mutmut_{n}" for n in (19, 21, 28)],
        "corner flags as 0/1 (or 0/2) integers: np.where reads them as the same booleans",
    ),
}


def config(module: str, tests: tuple[str, ...]) -> str:
    """mutmut's setup.cfg section for ``module`` and its ``tests``."""
    others = "\n    ".join(package for package in PACKAGES if not module.startswith(f"{package}/"))
    package = module.split("/", 1)[0]
    lines = [
        "[mutmut]",
        f"source_paths = {package}",
        f"only_mutate = {module}",
        f"also_copy =\n    {others}",
        "pytest_add_cli_args =\n    -p\n    no:nbmake\n    -o\n    addopts=\n    -q\n    -x",
        "pytest_add_cli_args_test_selection =\n    " + "\n    ".join(tests),
    ]
    return "\n".join(lines) + "\n"


def run(module: str, jobs: int, only: tuple[str, ...] = ()) -> int:
    """Mutate ``module`` in a scratch copy of the checkout (only the mutants named or matched by the
    ``only`` globs, if any); print the survivors and the counts; mutmut's exit code."""
    if module not in MODULES:
        raise SystemExit(f"no test selection for {module!r}; known: {', '.join(MODULES)}")
    tracked = subprocess.run(
        ["git", "ls-files"], cwd=ROOT, check=True, capture_output=True, text=True
    ).stdout.split()
    with tempfile.TemporaryDirectory(prefix="mutation-") as scratch:
        work = Path(scratch)
        for name in tracked:
            target = work / name
            target.parent.mkdir(parents=True, exist_ok=True)
            if (ROOT / name).is_file():
                shutil.copy2(ROOT / name, target)
        (work / "setup.cfg").write_text(config(module, MODULES[module]))
        mutmut = [sys.executable, "-m", "mutmut"]
        code = subprocess.run(
            [*mutmut, "run", "--max-children", str(jobs), *only], cwd=work, check=False
        ).returncode
        results = subprocess.run(
            [*mutmut, "results", "--all", "true"], cwd=work, check=False, capture_output=True, text=True
        )
        status = dict(line.strip().rsplit(": ", 1) for line in results.stdout.splitlines() if ": " in line)
        survivors = [name for name, verdict in status.items() if verdict in ("survived", "no tests")]
        for name in survivors:  # each survivor's diff, to judge it (a missing test, or equivalent)
            reason = EQUIVALENT.get(name)
            print(f"\n=== {name}" + (f"  (equivalent: {reason})" if reason else ""), flush=True)
            subprocess.run([*mutmut, "show", name], cwd=work, check=False)
        listed = sum(name in EQUIVALENT for name in survivors)
        tested = [verdict for verdict in status.values() if verdict != "not checked"]
        killed = sum(verdict in ("killed", "timeout") for verdict in tested)
        rate = killed / max(len(tested) - listed, 1)
        print(
            f"\n{module}: {len(tested)} mutants tested, {killed} killed, {len(survivors)} survived "
            f"({listed} of them listed as equivalent): {rate:.1%} of the non-equivalent ones killed"
        )
        return code


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python .ci/mutation.py", description=__doc__.splitlines()[0])
    parser.add_argument("module", nargs="?", help="e.g. allocators/pseudo_inverse.py")
    parser.add_argument("--jobs", type=int, default=2, help="mutants tested at once (default 2)")
    parser.add_argument("--list", action="store_true", help="the modules and their tests")
    parser.add_argument("--only", nargs="+", default=(), help="mutant names or globs to test (default all)")
    args = parser.parse_args(argv)
    if args.list or args.module is None:
        for module, tests in MODULES.items():
            print(f"{module}: {' '.join(tests)}")
        return 0
    return run(args.module, args.jobs, tuple(args.only))


if __name__ == "__main__":
    raise SystemExit(main())
