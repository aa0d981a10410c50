"""Mutation testing with mutmut, one module at a time, each against only the tests that cover it.

    pip install -e ".[mutation]"  # mutmut, the version whose mutant names EQUIVALENT uses
    python .ci/mutation.py allocators/pseudo_inverse.py [--jobs 2]
    python .ci/mutation.py plant/rigid_body.py --only 'plant.rigid_body.x__six__mutmut_*'
    python .ci/mutation.py allocators/exact.py --scratch /tmp/mutation-exact   # keep mutmut's state
    python .ci/mutation.py allocators/exact.py --only 'allocators.exact.x_*' --tests tests/test_exact.py
    python .ci/mutation.py --list

Not part of CI (it is CPU-heavy: one test run per mutant). For each module it copies the checkout's
tracked files into a scratch directory (so runs of different modules never share mutmut's ``mutants/``
folder, and the checkout stays clean), writes mutmut's ``[mutmut]`` section there with the module as the
only source to mutate and :data:`MODULES`' tests as the test selection, runs ``mutmut run`` and prints
``mutmut results`` (the surviving mutants). mutmut also runs, per mutant, only the tests that executed
the mutated function in its first, statistics-gathering run; a root ``conftest.py`` (:data:`ORDER`) runs
them fastest first, by the durations of that run, so that ``-x`` stops a killed mutant early. A mutant
is timed out after ``2 TIMEOUT_MULTIPLIER (t + 1)`` CPU seconds, t its tests' clean duration.

Equivalent mutants (no test can kill them: the program's behaviour does not change) are listed in
:data:`EQUIVALENT` with the reason, so that the kill rate is counted over the others.
"""

from __future__ import annotations

import argparse
import contextlib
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
        "tests/test_exact_edges.py",
        "--deselect=tests/test_exact.py::test_map_agrees_with_independent_lp_on_random_faults_bounds_and_demands",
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
#: The scratch checkout's root conftest. (1) mutmut hands each mutant's tests over in set order; this
#: sorts them by their durations in mutmut's statistics run (the cheapest first), so ``-x`` stops a killed
#: mutant early. (2) The oracles of ``tests/oracles.py`` are pure functions of their arguments that share
#: no code with the package (scipy's HiGHS on the test's own inputs), so their answers are memoised on
#: disk across mutants, keyed by the pickled arguments: a surviving mutant then costs only the code under
#: test, not 50 bisection LPs per case again. An argument computed by a mutant is a new key, computed fresh.
ORDER = '''"""Written by .ci/mutation.py (see ORDER there): tests fastest first, tests.oracles memoised."""
import functools
import hashlib
import json
import os
import pickle
from pathlib import Path

from tests import oracles

MEMO = Path("oracle-memo").resolve()
MEMO.mkdir(exist_ok=True)


def _memoised(function):
    @functools.wraps(function)
    def memoised(*args, **kwargs):
        key = pickle.dumps((function.__name__, args, sorted(kwargs.items())), protocol=4)
        path = MEMO / hashlib.sha256(key).hexdigest()
        if path.is_file():
            return pickle.loads(path.read_bytes())
        value = function(*args, **kwargs)
        temporary = path.with_suffix(f".{os.getpid()}")
        temporary.write_bytes(pickle.dumps(value))
        temporary.replace(path)
        return value

    return memoised


for _name in ORACLES:
    setattr(oracles, _name, _memoised(getattr(oracles, _name)))


def pytest_collection_modifyitems(items):
    stats = Path("mutmut-stats.json")
    if stats.is_file():
        durations = json.loads(stats.read_text()).get("duration_by_test", {})
        items.sort(key=lambda item: durations.get(item.nodeid, 0.0))
'''
#: The memoised oracles (each a pure function of its arguments; see ORDER).
ORACLES: tuple[str, ...] = (
    "linprog_linf",
    "utilisation_lp",
    "durham_lambda",
    "lexicographic_minimax",
    "box_utilisation_bisection",
    "least_l1_residual",
    "distinct_hyperplanes",
)
#: mutmut's CPU-time limit per mutant is 2 x this x (the tests' clean duration + 1 s); mutmut's default 15
#: let each looping mutant burn minutes. The clean duration is wall time on a loaded machine, so 3 still
#: leaves a mutant that runs its tests at the clean speed twice the time it needs.
TIMEOUT_MULTIPLIER = 3.0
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
    "allocators.pseudo_inverse.x_thrust_map__mutmut_70": (
        "2 W^-1 for W^-1 cancels (Eq. 17 prints 2 W^-1): c W^-1/2 (B c W^-1/2)^+ = W^-1/2 (B W^-1/2)^+"
    ),
    "allocators.pseudo_inverse.x_inverse_map__mutmut_13": "shape[0] == shape[1] already holds there",
    **dict.fromkeys(
        [f"allocators.pseudo_inverse.xǁPseudoInversePlanǁraw_thrust__mutmut_{n}" for n in (2, 4)],
        "the product with the float map makes any demand float: same thrust",
    ),
    **dict.fromkeys(
        [f"allocators.pseudo_inverse.xǁPseudoInversePlanǁ_solve__mutmut_{n}" for n in (40, 41)],
        "round-off <= 1e-12 beyond a bound is clipped by the safety net (BOUND_SLACK)",
    ),
    "allocators.pseudo_inverse.xǁPseudoInversePlanǁ_solve__mutmut_20": (
        "the static band computed again, not read from _inside: the same lower - ROUND_OFF, upper + ROUND_OFF"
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
    **dict.fromkeys(
        [f"plant.rigid_body.x_inverse_kinematics_rate__mutmut_{n}" for n in (22, 24)],
        "eta' only meets the float T^-1: same floats",
    ),
    "plant.rigid_body.x_inverse_kinematics_rate__mutmut_26": "eta'[3:7] of a 6-entry eta' is eta'[3:6]",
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
        + [f"allocators.exact.x__as_rows__mutmut_{n}" for n in (3, 5)]
        + [f"allocators.exact.xǁExactMapǁsolve__mutmut_{n}" for n in (3, 5)]
        + [f"allocators.exact.xǁExactMapǁsolve_many__mutmut_{n}" for n in (3, 5)],
        "numbers without dtype=float: the first division or product by float bounds or maps makes them float",
    ),
    **dict.fromkeys(
        [f"allocators.exact.xǁExactMapǁsolve__mutmut_{n}" for n in (9, 11)]
        + [f"allocators.exact.xǁExactMapǁsolve_many__mutmut_{n}" for n in (45, 48)],
        "max of a demand without initial=0: a demand has k >= 1 entries, so the same peak",
    ),
    "allocators.exact.xǁExactMapǁsolve_many__mutmut_61": "a zero row divided by 2 instead of 1 is still zero",
    **dict.fromkeys(
        [f"allocators.exact.x_linf_lp__mutmut_{n}" for n in (3, 5, 8, 10, 13, 18, 32, 45)]
        + [f"allocators.exact.x_utilisation__mutmut_{n}" for n in (3, 5)]
        + [f"allocators.exact.xǁExactMapǁoptimum__mutmut_{n}" for n in (3, 5)],
        "numbers without dtype=float (astype(None) is float64): linprog and the float bounds make them float",
    ),
    **dict.fromkeys(
        [f"allocators.exact.x_linf_lp__mutmut_{n}" for n in (102, 173)],
        "method='HIGHS': scipy reads the method name case-insensitively",
    ),
    **dict.fromkeys(
        [f"allocators.exact.x_linf_lp__mutmut_{n}" for n in (87, 157)],
        "method left out: scipy's linprog defaults to 'highs'",
    ),
    **dict.fromkeys(
        [f"allocators.exact.x_linf_lp__mutmut_{n}" for n in (24, 38)],
        "a missing box side as NaN bounds: scipy's linprog reads NaN bounds as unbounded, like None",
    ),
    **dict.fromkeys(
        [f"allocators.exact.x_linf_lp__mutmut_{n}" for n in (56, 59, 60)],
        "an infinite box side passed as -inf / inf instead of None: linprog reads both as unbounded",
    ),
    **dict.fromkeys(
        [f"allocators.exact.x_linf_lp__mutmut_{n}" for n in (65, 68, 69)],
        "zip's strict only matters for unequal lengths; both box sides have n entries by construction",
    ),
    "allocators.exact.x_linf_lp__mutmut_90": "min 2 t instead of min t: the same minimiser",
    "allocators.exact.x_linf_lp__mutmut_169": (
        "residual slacks p, q >= 1 instead of >= 0: p - q = A T - tau is unchanged and the objective "
        "sum(p + q) only shifts by 2k, so the same least-residual thrust"
    ),
    **dict.fromkeys(
        [f"allocators.exact.x_utilisation__mutmut_{n}" for n in (8, 10)],
        "max over m >= 1 thrusters needs no initial: the same value",
    ),
    **dict.fromkeys(
        ["allocators.exact.xǁExactMapǁoptimum__mutmut_34", "allocators.exact.x_utilisation__mutmut_20"],
        "one value as np.float64 instead of float: np.float64 is a float subclass, equal values",
    ),
    **dict.fromkeys(
        [f"allocators.exact.xǁExactMapǁbuild__mutmut_{n}" for n in (34, 35)],
        "maps and tree are set together by one call (or both stay None), so and / or between them agree",
    ),
    **dict.fromkeys(
        [f"allocators.exact.xǁExactMapǁbuild__mutmut_{n}" for n in (52, 53, 54, 82)],
        "the flat batch path built for other sizes (or not at all) while no facet is degenerate: the flat "
        "and the grouped paths give the same M_f tau (to rounding)",
    ),
    **dict.fromkeys(
        ["allocators.exact.x_spanned_planes__mutmut_19", "allocators.exact.x_spanned_planes__mutmut_107"],
        "full_matrices=True is numpy's default",
    ),
    **dict.fromkeys(
        [f"allocators.exact.x__planes__mutmut_{n}" for n in (14, 15)],
        "the bases of a 1-D layout's plane: read only for degenerate facets, and 1-D facets never are",
    ),
    "allocators.exact.x__planes__mutmut_27": "a limit of MAX_FACETS / 2 as a float: the same comparisons",
    **dict.fromkeys(
        [f"allocators.exact.xǁ_Reducedǁof__mutmut_{n}" for n in (12, 15, 24, 25)],
        "with no live thruster the mask and the reduced matrix are never read (rank 0 returns before)",
    ),
    **dict.fromkeys(
        [f"allocators.exact.xǁ_Reducedǁof__mutmut_{n}" for n in (28, 30, 31)],
        "full_matrices True (numpy's default): the first r left singular vectors are the same",
    ),
    "allocators.exact.xǁ_Reducedǁof__mutmut_37": (
        "full rank kept in SVD coordinates instead of the identity: an orthonormal change of basis of the "
        "range, the same map to rounding (rank == m only when m = k, where both branches agree)"
    ),
    **dict.fromkeys(
        [f"allocators.exact.xǁ_Levelǁbuild__mutmut_{n}" for n in (30, 34, 35)],
        "zip's strict only matters for unequal lengths; normals, masks and bases have one row per plane",
    ),
    "allocators.exact.xǁ_Levelǁbuild__mutmut_77": (
        "s >= 0 vs > 0: a column outside the plane has |h.a_i| > PLANE_TOL |a_i| > 0, never s = 0"
    ),
    "allocators.exact.x_spanned_planes__mutmut_44": (
        "|h.a_i| < vs <= PLANE_TOL |a_i|: differ only when both sides are equal to the last bit"
    ),
    **dict.fromkeys(
        [f"allocators.exact.x_spanned_planes__mutmut_{n}" for n in (46, 47)],
        "n = 62 by np.unique or n = 63 by bit codes (bits 0-62 fit an int64): the same distinct masks",
    ),
    **dict.fromkeys(
        [f"allocators.exact.x_spanned_planes__mutmut_{n}" for n in (52, 54, 56)],
        "codes 2 << i (n <= 62: still distinct, below 2^63) or arange's default int64: the same masks",
    ),
    **dict.fromkeys(
        [f"allocators.exact.x_spanned_planes__mutmut_{n}" for n in (4, 6)],
        "subsets of k - 1 >= 1 indices without dtype=intp: numpy makes them int64, which is intp here",
    ),
    "allocators.exact.xǁExactMapǁbuild__mutmut_41": (
        "two zero score rows instead of one on the rank-0 / LP path: argmax of equal zeros picks row 0 alike"
    ),
    "allocators.exact.xǁ_Nodeǁcompose__mutmut_5": (
        "= instead of +=: a degenerate facet's map leaves its in-plane rows zero for the nested level"
    ),
    **dict.fromkeys(
        [f"allocators.exact.x__product__mutmut_{n}" for n in (11, 17, 19, 26)],
        "another positive row block (or step 1 over overlapping blocks): every row gets the same product",
    ),
    "allocators.exact.xǁExactMapǁsolve_many__mutmut_118": "t* < 1 vs <= 1: see solve__mutmut_51",
    "allocators.exact.xǁExactMapǁsolve_many__mutmut_71": "< vs <= RANGE_TOL: see _uncontrollable__mutmut_7",
    "allocators.exact.xǁExactMapǁsolve_many__mutmut_130": (
        "1 / 2 instead of 1 / 1 where t = 0: such rows have t* = 0 <= 1, so that factor is never picked"
    ),
    "allocators.exact.xǁExactMapǁsolve_many__mutmut_97": (
        "take_along_axis without axis=1: numpy >= 2.3 defaults to axis=-1, the same axis of the 2-D scores "
        "(on numpy 2.0-2.2 axis is required and every batch test fails)"
    ),
    **dict.fromkeys(
        [f"allocators.exact.xǁExactMapǁsolve_many__mutmut_{n}" for n in (18, 19, 20, 23, 24, 28, 29, 30, 31)],
        "another positive block size: rows are solved independently, so any blocking gives the same rows",
    ),
    "allocators.exact.xǁExactMapǁsolve__mutmut_51": (
        "t* < 1 vs <= 1: at t* = 1 exactly t = 1 / peak, so the factors peak and 1 / t agree to one rounding"
    ),
    "allocators.exact.xǁAttainableǁgauge__mutmut_23": (
        "rank 0, |x| > 1 vs > 0: off_range then sets every nonzero row to inf alike"
    ),
    **dict.fromkeys(
        [f"allocators.exact.xǁAttainableǁvertices__mutmut_{n}" for n in (66, 68)],
        "numpy's default rank tolerance (~1e-15 |g|) for 1e-9 |g|: a corner's tight normals either span the "
        "range with singular values far above both (distinct planes are PLANE_TOL apart) or miss a direction "
        "(singular value ~1e-16 |g|), ranked alike by both",
    ),
    "allocators.exact.xǁAttainableǁvertices__mutmut_85": (
        "corner images deduplicated at 13 decimals instead of 12: duplicates (parallel generators) differ by "
        "round-off ~1e-16, merged alike"
    ),
    "allocators.exact.xǁAttainableǁvertices__mutmut_39": (
        "score > vs >= 1 - 1e-9: differ only for a corner whose score equals 1 - 1e-9 to the last bit"
    ),
    "allocators.exact.xǁExactMapǁ_uncontrollable__mutmut_4": (
        "rank 0 judged controllable: the map of rank 0 is zero, so the thrust and t are zero anyway"
    ),
    "allocators.exact.xǁExactMapǁ_uncontrollable__mutmut_7": (
        "< vs <= RANGE_TOL |x|: differ only when both norms are equal to the last bit (x = 0 returns earlier)"
    ),
    "allocators.exact.x__grouped__mutmut_13": (
        "bincount without minlength: only trailing zero counts go missing, and flatnonzero skips zeros alike"
    ),
    "allocators.exact.x__grouped__mutmut_22": (
        "each facet's slice runs to the end: later facets (ascending) overwrite the extra rows, same result"
    ),
    "allocators.exact.xǁExactMapǁ_rows__mutmut_1": (
        "the flat path skipped: a faster route to the same M_f tau as the grouped path (equal to rounding)"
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
        f"also_copy =\n    {others}\n    conftest.py",
        f"timeout_multiplier = {TIMEOUT_MULTIPLIER}",
        "pytest_add_cli_args =\n    "
        + "\n    ".join(["-p", "no:nbmake", "-p", "no:cacheprovider", "-o", "addopts=", "-q", "-x"]),
        "pytest_add_cli_args_test_selection =\n    " + "\n    ".join(tests),
    ]
    return "\n".join(lines) + "\n"


def run(
    module: str,
    jobs: int,
    only: tuple[str, ...] = (),
    scratch: str | None = None,
    tests: tuple[str, ...] = (),
) -> int:
    """Mutate ``module`` in a scratch copy of the checkout (only the mutants named or matched by the
    ``only`` globs, if any); print the survivors and the counts; mutmut's exit code.

    ``scratch``: a directory to keep (mutmut's results and statistics stay there, so a second call only
    tests what changed or what ``only`` names); by default a temporary one, removed afterwards.
    ``tests``: pytest arguments in place of :data:`MODULES`' selection (e.g. every test file that touches the
    module, to re-test the survivors of a run with the fast selection).
    """
    if module not in MODULES:
        raise SystemExit(f"no test selection for {module!r}; known: {', '.join(MODULES)}")
    tracked = subprocess.run(
        ["git", "ls-files"], cwd=ROOT, check=True, capture_output=True, text=True
    ).stdout.split()
    with contextlib.ExitStack() as stack:
        if scratch is None:
            scratch = stack.enter_context(tempfile.TemporaryDirectory(prefix="mutation-"))
        work = Path(scratch)
        for name in tracked:
            target = work / name
            target.parent.mkdir(parents=True, exist_ok=True)
            if (ROOT / name).is_file():
                shutil.copy2(ROOT / name, target)
        (work / "setup.cfg").write_text(config(module, tests or MODULES[module]))
        (work / "conftest.py").write_text(ORDER.replace("ORACLES", repr(ORACLES)))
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
    parser.add_argument("--scratch", metavar="DIR", help="keep mutmut's state here (default: temporary)")
    parser.add_argument("--tests", nargs="+", default=(), help="pytest arguments instead of MODULES'")
    args = parser.parse_args(argv)
    if args.list or args.module is None:
        for module, tests in MODULES.items():
            print(f"{module}: {' '.join(tests)}")
        return 0
    return run(args.module, args.jobs, tuple(args.only), args.scratch, tuple(args.tests))


if __name__ == "__main__":
    raise SystemExit(main())
