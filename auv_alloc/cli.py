"""``auv-alloc``: the allocators and the paper from the command line.

A subcommand is a function ``(args) -> exit code`` registered with :func:`subcommand`, together with the
function that adds its own arguments; :func:`main` builds the parser from the registry. Only the chosen
subcommand's arguments are built, and every heavy import (numpy, pandas, the allocators, the closed
loop) happens inside the subcommand, so ``auv-alloc --help`` starts at once.

Every argument, and the output directory (created and probed for writing), is checked before any work
starts. Expected failures (bad input, a missing optional dependency, an unreadable file) print one line
on stderr and return a non-zero code; ``--debug`` shows the traceback instead. Long commands show a
progress bar on stderr; stdout carries only results.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import sys
import tempfile
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, NoReturn

if TYPE_CHECKING:
    import numpy as np

    from auv_alloc.firmware import FirmwareLayout
    from benchmarks.cases import Layout
    from plant.vehicle_file import VehicleDescription

#: The first line of ``auv-alloc --help``.
DESCRIPTION = (
    "Thruster allocation and fault-tolerant tracking for underwater vehicles: the allocators, "
    "their benchmark and the Odin paper (Tables 1-2, Figs. 9-15) from the command line."
)
#: How ``--effectiveness`` files are read (also in the README).
EFFECTIVENESS_FORMAT = (
    "a k x m matrix B (one row per DOF, one column per thruster, normalised as Eq. 12): "
    ".npy (numpy.save), .csv (comma-separated) or any other name (whitespace-separated text); "
    "lines starting with # are comments"
)
#: What ``--vehicle`` takes (also in the README and docs/your-vehicle.md).
VEHICLE_FORMAT = (
    "a built-in vehicle (odin, bluerov2-heavy), an ArduSub frame (ardusub-vectored-6dof, ...), or a file: "
    "a vehicle file (.toml, format in plant/vehicle_file.py; examples in examples/vehicles/), a PX4 "
    "airframe (CA_ROTOR_* parameters) or an ArduSub script (Motors_6DoF:add_motor calls)"
)
MICRO = "\N{MICRO SIGN}s"


class UsageError(ValueError):
    """The command line itself is wrong (unknown option, missing value, malformed key=value)."""


class _Parser(argparse.ArgumentParser):
    """An argparse parser that raises instead of printing usage and exiting."""

    def error(self, message: str) -> NoReturn:
        raise UsageError(f"{self.prog}: {message}")


Run = Callable[[argparse.Namespace], int]
Arguments = Callable[[argparse.ArgumentParser], None]


@dataclass(frozen=True)
class Subcommand:
    """One ``auv-alloc`` subcommand: its name, one-line help, the function that runs it and its arguments."""

    name: str
    help: str
    run: Run
    arguments: Arguments


SUBCOMMANDS: dict[str, Subcommand] = {}


def _no_arguments(parser: argparse.ArgumentParser) -> None:
    """The arguments of a subcommand that takes none."""


def subcommand(name: str, help: str, arguments: Arguments = _no_arguments) -> Callable[[Run], Run]:
    """Register ``run`` as ``auv-alloc <name>``; ``arguments`` adds its options to its parser."""

    def register(run: Run) -> Run:
        SUBCOMMANDS[name] = Subcommand(name, help, run, arguments)
        return run

    return register


# -- argument types: each error names its option (argparse prefixes "argument --x: ") ----------------


def number(text: str) -> float:
    """A float, ``inf`` and ``nan`` included (the allocator, not the parser, says why they are refused)."""
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text.strip()!r}") from None


def positive_number(text: str) -> float:
    """A finite float > 0."""
    value = number(text)
    if not (math.isfinite(value) and value > 0.0):
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text.strip()!r}")
    return value


def _integer(text: str, smallest: int, what: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected {what}, got {text.strip()!r}") from None
    if value < smallest:
        raise argparse.ArgumentTypeError(f"expected {what}, got {text.strip()!r}")
    return value


def positive_integer(text: str) -> int:
    """An integer >= 1 (e.g. ``--jobs``)."""
    return _integer(text, 1, "an integer >= 1")


def non_negative_integer(text: str) -> int:
    """An integer >= 0 (e.g. ``--seed``)."""
    return _integer(text, 0, "a non-negative integer")


def _numbers_stay_values(argv: Sequence[str]) -> list[str]:
    """Negative numbers such as ``-inf`` or ``-1e-3`` (and lists such as ``-0.8,-1``) as values, not option
    names.

    argparse takes only ``-1`` and ``-.5`` style tokens for negative numbers; any other token starting
    with ``-`` reads as an option. A leading space keeps the token a value and ``float`` ignores it.
    """
    fixed = []
    for token in argv:
        if token.startswith("-") and not token.startswith("--"):
            try:
                [float(part) for part in token.split(",")]  # a number, or --bounds' -0.8,-0.8,...
            except ValueError:
                pass
            else:
                token = f" {token}"
        fixed.append(token)
    return fixed


# -- shared helpers ------------------------------------------------------------------------------------


def parse_option(text: str) -> tuple[str, Any]:
    """``key=value`` -> (key, value); the value as a Python literal where it is one, else the string."""
    import ast

    key, sep, value = text.partition("=")
    if not sep or not key:
        raise UsageError(f"--option wants key=value, got {text!r}")
    try:
        return key, ast.literal_eval(value)
    except (ValueError, SyntaxError):
        return key, value


def load_matrix(path: str) -> np.ndarray:
    """The matrix in ``path``, read as :data:`EFFECTIVENESS_FORMAT` says; ``ValueError`` if it has none."""
    import numpy as np

    source = Path(path)
    with contextlib.suppress(OSError, UnicodeDecodeError):
        head = source.read_text()[:100_000] if source.suffix != ".npy" else ""
        if source.suffix == ".toml" or "CA_ROTOR_COUNT" in head or "add_motor" in head:
            raise UsageError(
                f"--effectiveness {path}: a vehicle file, PX4 airframe or ArduSub script, not a matrix; "
                "pass it as --vehicle FILE"
            )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # numpy's "input contained no data": an error below
        try:
            if source.suffix == ".npy":
                loaded = np.load(source, allow_pickle=False)
            else:
                delimiter = "," if source.suffix == ".csv" else None
                loaded = np.loadtxt(source, delimiter=delimiter, ndmin=2)
        except ValueError as exc:
            raise ValueError(f"{path}: not a matrix of numbers ({exc})") from None
    if not isinstance(loaded, np.ndarray):  # an .npz archive under an .npy name
        loaded.close()
        raise ValueError(
            f"{path}: an .npz archive (of {', '.join(loaded.files)}), not one .npy array; "
            "save the matrix with numpy.save, or pass it as .csv / .txt"
        )
    matrix = loaded
    if matrix.size == 0:
        raise ValueError(f"{path}: the file holds no numbers; expected {EFFECTIVENESS_FORMAT}")
    return matrix


def load_layout(path: str) -> Layout:
    """A :class:`benchmarks.cases.Layout` named by the file's stem, from :func:`load_matrix`."""
    from benchmarks.cases import Layout

    return Layout(Path(path).stem, load_matrix(path))


def check_names(names: Sequence[str]) -> None:
    """Fail early on a misspelt allocator name, with the registry's own error listing the valid ones."""
    import allocators
    from allocators.registry import allocator_class

    unknown = [name for name in names if name not in allocators.names()]
    if unknown:
        allocator_class(unknown[0])  # raises UnknownAllocatorError


def output_directory(path: str) -> Path:
    """``path`` as a directory that exists and takes files: created if needed, probed with a temp file.

    Called after every other check and before any work, so a bad ``--out`` fails at once.
    """
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise UsageError(f"--out {path}: exists and is not a directory")
    try:
        out.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=out):
            pass
    except OSError as exc:
        raise UsageError(f"--out {path}: cannot write there ({exc.strerror or exc})") from None
    return out


def _effectiveness_argument(parser: argparse.ArgumentParser, **options: Any) -> None:
    parser.add_argument("--effectiveness", metavar="FILE", help=f"{EFFECTIVENESS_FORMAT}", **options)


def _vehicle_option(
    parser: argparse.ArgumentParser | argparse._MutuallyExclusiveGroup, **options: Any
) -> None:
    parser.add_argument("--vehicle", metavar="NAME|FILE", help=VEHICLE_FORMAT, **options)


def load_vehicle(text: str) -> VehicleDescription:
    """``--vehicle NAME|FILE`` read (``plant.vehicle_file.resolve``); a bad one is a one-line UsageError
    naming the option, the key and the valid choices."""
    from plant.vehicle_file import VehicleFileError, resolve

    try:
        return resolve(text)
    except VehicleFileError as exc:
        raise UsageError(f"--vehicle {exc}") from None


def bound_value(text: str) -> float | tuple[float, ...]:
    """One bound: a number for every thruster, or one number per thruster separated by commas."""
    values = tuple(number(part) for part in text.split(","))
    return values[0] if len(values) == 1 else values


def _bounds_argument(parser: argparse.ArgumentParser, applies: str) -> None:
    parser.add_argument(
        "--bounds",
        nargs=2,
        type=bound_value,
        metavar=("LOWER", "UPPER"),
        help=f"normalised thrust bounds of {applies}: each a number or m comma-separated numbers, "
        "lower < 0 < upper (default -1 1, or the vehicle's)",
    )


def checked_bounds(bounds: Sequence[object], thrusters: int) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """``--bounds`` checked against ``thrusters`` (``allocators.validation.check_bounds``), as tuples."""
    from allocators.validation import check_bounds

    try:
        lower, upper = check_bounds(tuple(bounds), thrusters)
    except ValueError as exc:
        raise UsageError(f"--bounds: {exc}") from None
    return tuple(lower.tolist()), tuple(upper.tolist())


def _kind(default: Any) -> tuple[tuple[type, ...], str] | None:
    """The types an option with ``default`` takes, and their name (``None``: any)."""
    if isinstance(default, bool):
        return (bool,), "True or False"
    if isinstance(default, int):
        return (int,), "an integer"
    if isinstance(default, float):
        return (int, float), "a number"
    kinds: dict[type, str] = {
        str: "a string",
        dict: "a dict such as {'key': 1}",
        tuple: "a tuple such as (1, 2)",
    }
    for kind, name in kinds.items():
        if isinstance(default, kind):
            return ((tuple, list) if kind is tuple else (kind,)), name
    return None


def checked_options(name: str, texts: Sequence[str]) -> dict[str, Any]:
    """``--option KEY=VALUE`` of allocator ``name``: each key one the allocator takes and each value of
    its default's type, else a one-line UsageError naming the option and the valid choices."""
    from allocators.registry import options as registry_options

    valid = registry_options(name)
    chosen: dict[str, Any] = {}
    for text in texts:
        key, value = parse_option(text)
        if key not in valid:
            raise UsageError(
                f"--option {key}: {name} does not take the option {key!r}; valid options: {', '.join(valid)}"
            )
        kind = _kind(valid[key])
        if kind is not None and (
            (isinstance(value, bool) and bool not in kind[0]) or not isinstance(value, kind[0])
        ):
            raise UsageError(
                f"--option {text}: {key} takes {kind[1]} (default {valid[key]!r}), got {value!r}"
            )
        chosen[key] = value
    return chosen


# -- list / describe -------------------------------------------------------------------------------------


def _options_text(name: str) -> str:
    from allocators.registry import options as registry_options

    try:
        options = registry_options(name)
    except ImportError as exc:
        return f"(unavailable: {' '.join(str(exc).split())})"
    return ", ".join(f"{key}={value!r}" for key, value in options.items()) or "(no options)"


def _list_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--options",
        action="store_true",
        help="also each allocator's options with their defaults (imports every backend: slower)",
    )


@subcommand("list", "list the registered allocators", _list_arguments)
def list_allocators(args: argparse.Namespace) -> int:
    """One line per registered allocator: its name and description (``--options``: and its options)."""
    import allocators

    described = allocators.describe()
    options: dict[str, str] = {}
    if args.options:  # imports every backend, a second or two: a progress bar on stderr meanwhile
        from tqdm import tqdm

        for name in tqdm(described, desc="reading options", unit="allocator", leave=False):
            options[name] = _options_text(name)
    for name, text in described.items():
        print(f"{name:12s} {text}")
        if name in options:
            print(f"{'':12s}   options: {options[name]}")
    return 0


def _describe_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("name", help="a registered allocator (see auv-alloc list)")


@subcommand(
    "describe", "one allocator: its description, class and options with defaults", _describe_arguments
)
def describe(args: argparse.Namespace) -> int:
    """What ``auv-alloc describe NAME`` prints: description, implementing class, options and defaults."""
    from allocators.registry import REGISTRY, allocator_class
    from allocators.registry import options as registry_options

    check_names([args.name])
    text = REGISTRY[args.name].description
    print(f"{args.name}: {text}")
    try:
        cls = allocator_class(args.name)
        print(f"class    {cls.__module__}.{cls.__qualname__}")
        options = registry_options(args.name)
    except ImportError as exc:
        print(f"options  unavailable: {' '.join(str(exc).split())}")
        return 0
    print("options" + ("" if options else "  (none)"))
    for key, value in options.items():
        print(f"  {key} = {value!r}")
    return 0


# -- allocate ----------------------------------------------------------------------------------------------

#: ``allocate`` times this many calls after the first and prints their median.
WARM_CALLS = 5


def _allocate_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--demand", type=number, nargs="+", required=True, help="normalised tau, k values (negatives welcome)"
    )
    parser.add_argument(
        "--weights", type=number, nargs="+", help="thruster weights in [0, 1] (default: healthy)"
    )
    parser.add_argument("--allocator", default="linf", help="registered name (default: linf)")
    parser.add_argument(
        "--option",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="allocator option (repeatable; auv-alloc describe NAME lists them)",
    )
    layout = parser.add_mutually_exclusive_group()
    _vehicle_option(layout)
    layout.add_argument("--effectiveness", metavar="FILE", help=EFFECTIVENESS_FORMAT)
    _bounds_argument(parser, "the thrusters")
    parser.epilog = (
        f"--vehicle NAME|FILE: {VEHICLE_FORMAT}. --effectiveness FILE: {EFFECTIVENESS_FORMAT}. "
        "Default: Odin's B (Eq. 12)."
    )


@subcommand("allocate", "allocate one demand and print the thrust", _allocate_arguments)
def allocate(args: argparse.Namespace) -> int:
    """Allocate ``--demand``; print thrust, achieved force, status and the warm median solve time."""
    import numpy as np

    import allocators
    from benchmarks.markdown import cell_text

    check_names([args.allocator])
    options = checked_options(args.allocator, args.option)
    effectiveness: np.ndarray | None = None
    bounds: object = None
    if args.vehicle is not None:
        vehicle = load_vehicle(args.vehicle)
        effectiveness, bounds = vehicle.effectiveness, vehicle.bounds
    elif args.effectiveness is not None:
        effectiveness = load_matrix(args.effectiveness)
    if args.bounds is not None:
        if "bounds" in options:
            raise UsageError("--bounds and --option bounds=...: give the bounds once")
        thrusters = 4 if effectiveness is None else np.shape(effectiveness)[1]
        bounds = checked_bounds(args.bounds, thrusters)
    if bounds is not None and "bounds" not in options:
        options["bounds"] = bounds
    allocator = allocators.create(args.allocator, effectiveness, **options)
    search = getattr(allocator, "search", None)
    if search is not None:  # the QPSO-based allocators: what the calls cost, said before making them
        print(
            f"note: {args.allocator} searches with QPSO, {search.particles} particles x {search.iterations} "
            f"iterations per call, {1 + WARM_CALLS} calls (the first and {WARM_CALLS} timed); "
            "--option iterations=N changes it",
            file=sys.stderr,
        )
    allocation = allocator.allocate(args.demand, args.weights)
    warm = [allocator.allocate(args.demand, args.weights).solve_time for _ in range(WARM_CALLS)]
    lines = {
        "allocator": allocation.method,
        "demand": allocation.demand,
        "weights": allocation.weights,
        "thrust": allocation.thrust,
        "achieved": allocation.achieved,
        "feasible": allocation.feasible,
        "status": allocation.status,
        "time": f"{1e6 * float(np.median(warm)):.1f} {MICRO} (solve time, median of {WARM_CALLS} warm calls; "
        f"first call {1e6 * allocation.solve_time:.1f} {MICRO})",
    }
    for label, value in lines.items():
        print(f"{label:10s} {cell_text(value, digits=6)}")
    return 0


# -- tables ------------------------------------------------------------------------------------------------


def _tables_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", metavar="DIR", help="also write DIR/paper_tables.csv and .md")


@subcommand("tables", "Tables 1 and 2 of the paper next to ours", _tables_arguments)
def paper_tables(args: argparse.Namespace) -> int:
    """Print Tables 1-2, published and ours; with ``--out`` also write them."""
    from auv_alloc import experiments, tables

    out = None if args.out is None else output_directory(args.out)
    frame = tables.paper_tables()
    print(tables.paper_tables_markdown(frame))
    if out is not None:
        for path in experiments.write_tables(frame, out):
            print(f"wrote {path}")
    return 0


# -- bench -------------------------------------------------------------------------------------------------


def _bench_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--allocators", nargs="+", metavar="NAME", help="default: every registered allocator")
    parser.add_argument("--cases", nargs="+", metavar="GLOB", help="case id patterns, e.g. 'odin/table-*/*'")
    parser.add_argument(
        "--seed", type=non_negative_integer, default=0, help="seed of the random cases (default 0)"
    )
    _effectiveness_argument(parser, nargs="+", default=[])
    _bounds_argument(parser, "the --effectiveness layouts")
    _vehicle_option(parser, nargs="+", default=[])
    parser.add_argument("--jobs", type=positive_integer, help="worker processes (default: all cores)")
    parser.add_argument(
        "--scheduler", metavar="ADDR", help="Dask distributed scheduler, e.g. tcp://host:8786 (extra: [dask])"
    )
    parser.add_argument("--resume", action="store_true", help="reuse the chunks already in DIR")
    parser.add_argument(
        "--all-cases",
        action="store_true",
        help="on your layouts the full case set, Odin's recipe with its 3^k demand grid (9984 cases on a "
        "6 x 8; with every allocator more than an hour on 2 busy cores, most of it QPSO)",
    )
    parser.add_argument("--no-plots", dest="plots", action="store_false", help="skip the figures")
    parser.add_argument("--out", metavar="DIR", required=True, help="results directory")
    parser.epilog = (
        f"--effectiveness FILE ...: layouts of your own, each {EFFECTIVENESS_FORMAT}. "
        f"--vehicle NAME|FILE ...: layouts with their own bounds, each {VEHICLE_FORMAT}. "
        "Without either, Odin's cases; with them, only theirs (name --vehicle odin to add Odin's). "
        f"Your layouts get {OWN_CASES_TEXT} (--all-cases: the full set; --cases selects from the full "
        f"set). {QPSO_BUDGET}. The reported wall time counts building the cases and allocating them."
    )


#: The cases of a layout of your own, unless ``--all-cases`` or ``--cases``: the fault patterns of
#: ``benchmarks.cases`` (healthy, each thruster dead, 4 random partial faults), each with these demands.
#: A choice: the 3^k grid of Odin's recipe is 728 demands per fault on 6 DOFs, and QPSO (``qpso`` and
#: ``hybrid``, tens of ms a call on 8 thrusters) makes that set take more than an hour on 2 busy cores;
#: this one took 78 s there (docs/your-vehicle.md).
OWN_CASES: dict[str, int] = {"random_demands": 10, "boundary": 5}
#: The demand kinds of :data:`OWN_CASES` (the grid left out).
OWN_KINDS: tuple[str, ...] = ("random", "boundary", "beyond")
OWN_CASES_TEXT = (
    "per fault pattern (healthy, each thruster dead, 4 random partial faults) 10 random demands, 5 on the "
    "boundary of the attainable set and 5 beyond it, no grid"
)
#: What the QPSO-based allocators spend per call, said in ``bench --help`` and on stderr.
QPSO_BUDGET = (
    "qpso and hybrid search with QPSO, 30 particles x 100 iterations per call (their defaults): on 8 "
    "thrusters most of the run's time"
)


def own_cases(layouts: Sequence[Layout], seed: int) -> Any:
    """The :data:`OWN_CASES` set of ``layouts``, its progress bar on stderr."""
    from benchmarks.cases import build_cases

    patterns = [f"{layout.name}/*/{kind}-*" for layout in layouts for kind in OWN_KINDS]
    return build_cases(layouts, seed=seed, patterns=patterns, progress=True, **OWN_CASES)


def available(names: Sequence[str], layouts: Sequence[Layout] = ()) -> tuple[list[str], list[str]]:
    """(the allocators of ``names`` that can be built here, one note per allocator left out): an
    allocator whose optional backend is missing, or that cannot be built on any of ``layouts`` (e.g.
    ``qpso-1d`` on a layout whose null space is not one-dimensional), is left out with a note saying why.
    """
    import allocators

    usable, notes = [], []
    for name in names:
        try:
            allocators.create(name)
        except ImportError as exc:
            notes.append(f"skipping {name}: {' '.join(str(exc).split())}")
            continue
        reasons = []
        for layout in layouts:
            bounds = {} if layout.bounds is None else {"bounds": layout.bounds}
            try:
                allocators.create(name, layout.effectiveness, **bounds)
            except ValueError as exc:
                reasons.append(f"on {layout.name}: {' '.join(str(exc).split())}")
        if layouts and len(reasons) == len(layouts):
            notes.append(f"skipping {name}: cannot be built {'; '.join(reasons)}")
        else:
            usable.append(name)
    return usable, notes


@subcommand("bench", "run the allocator benchmark and summarise it", _bench_arguments)
def bench(args: argparse.Namespace) -> int:
    """Every allocator on every case: results, summaries and plots in ``--out``."""
    import time

    import allocators
    from benchmarks import files, runner, summary
    from benchmarks.cases import ODIN, CaseSet, Layout, build_cases
    from benchmarks.markdown import markdown_table, with_units

    names = args.allocators or allocators.names()
    check_names(names)
    layouts = [load_layout(path) for path in args.effectiveness]
    if args.bounds is not None:
        layouts = [Layout(x.name, x.effectiveness, checked_bounds(args.bounds, x.thrusters)) for x in layouts]
    axes: dict[str, tuple[str, ...]] = {}
    with_odin = not layouts and not args.vehicle
    for text in args.vehicle:
        vehicle = load_vehicle(text)
        if vehicle.name == ODIN.name:  # Odin's own cases, Odin's recipe
            with_odin = True
            continue
        bounds = (tuple(vehicle.bounds[0].tolist()), tuple(vehicle.bounds[1].tolist()))
        layouts.append(Layout(vehicle.name, vehicle.effectiveness, bounds))
        axes[vehicle.name] = vehicle.axes
    names, notes = available(names, [*([ODIN] if with_odin else []), *layouts])
    for note in notes:
        print(f"auv-alloc bench: {note}", file=sys.stderr)
    if not names:
        raise UsageError("no allocator of --allocators can run here (see the notes above)")
    if args.scheduler is not None:
        runner.require_dask()
    if args.plots:
        from benchmarks import plots  # noqa: F401  (without matplotlib: the install hint, before any work)
    out = output_directory(args.out)
    if layouts and {"qpso", "hybrid"} & set(names):
        print(f"auv-alloc bench: {QPSO_BUDGET}", file=sys.stderr)
    start = time.perf_counter()
    if args.cases or args.all_cases or not layouts:
        everyone = (ODIN, *layouts) if with_odin else tuple(layouts)
        cases = build_cases(everyone, seed=args.seed, patterns=args.cases, progress=True)
    else:
        cases = own_cases(layouts, args.seed)
        if with_odin:
            odin = build_cases((ODIN,), seed=args.seed, progress=True)
            cases = CaseSet((ODIN, *cases.layouts), odin.cases + cases.cases)
    sweep = runner.run(
        cases, names, jobs=args.jobs, scheduler=args.scheduler, results_dir=out, resume=args.resume
    )
    wall = time.perf_counter() - start
    print(markdown_table(with_units(summary.summarise(sweep.results))))
    for path in files.write_benchmark(sweep.results, out, draw=args.plots):
        print(f"wrote {path}")
    if args.plots:
        for path in layout_figures(sweep.results, layouts, axes, out / "plots"):
            print(f"wrote {path}")
    print(
        f"{len(sweep.results)} rows, {len(sweep.computed)} chunks computed, {len(sweep.reused)} reused, "
        f"wall time {wall:.1f} s (building the cases and allocating them); results in {out}"
    )
    return 0


def layout_figures(
    results: Any, layouts: Sequence[Layout], axes: dict[str, tuple[str, ...]], folder: Path
) -> list[Path]:
    """``benchmarks.plots.plot_all`` for each of your layouts that has rows, into ``folder/<name>/``:
    its runtime, error against runtime and the attainable slice through its first two DOFs (named from
    the vehicle's ``axes``, else tau_1, tau_2), healthy, under its bounds."""
    from benchmarks import plots

    written: list[Path] = []
    for layout in layouts:
        rows = results[results["layout"] == layout.name]
        if not len(rows):
            continue
        names = axes.get(layout.name) or tuple(f"{j + 1}" for j in range(layout.dofs))
        written += plots.plot_all(
            rows,
            folder / layout.name,
            slice_weights=(1.0,) * layout.thrusters,
            effectiveness=layout.effectiveness,
            bounds=layout.bounds,
            labels=[f"tau_{name}" for name in names],
        )
    return written


# -- simulate ----------------------------------------------------------------------------------------------


def _simulate_arguments(parser: argparse.ArgumentParser) -> None:
    import controllers
    from auv_alloc import experiments
    from closedloop import conditions, scenarios
    from plant import vehicles

    parser.add_argument(
        "scenario",
        choices=scenarios.names(),
        help="Sec. 5.1, 5.2 or 5.3 (Odin), or a 6-DOF scenario (BlueROV2 Heavy)",
    )
    parser.add_argument(
        "--allocator",
        metavar="NAME",
        help=f"default: {experiments.PAPER_ALLOCATOR} (Odin, the paper's) or linf (the Heavy) with fault "
        f"accommodation (FA), {experiments.UNACCOMMODATED_ALLOCATOR} without",
    )
    six_dof = controllers.names(vehicles.get("bluerov2-heavy").parameters)
    parser.add_argument(
        "--controller",
        choices=list(dict.fromkeys([*controllers.names(), *six_dof])),
        help="default: cascaded on circle / sinusoid, all four on comparison; 6 DOF: cascaded, and "
        f"cascaded and pid on a healthy twin (valid there: {', '.join(six_dof)})",
    )
    _vehicle_option(parser)
    parser.add_argument(
        "--conditions", choices=conditions.names(), help="water, sensors and thrusters (default: ideal)"
    )
    parser.add_argument(
        "--fault-knowledge",
        choices=("true", "estimated"),
        default="true",
        help="what the runs with FA are told of the faults: the true weights (default) or the estimator's",
    )
    parser.add_argument(
        "--seed", type=non_negative_integer, default=0, help="seed of every random source (default 0)"
    )
    parser.add_argument(
        "--rate-box",
        action="store_true",
        help="the allocator gets, as per-call bounds, the commands the thrusters' rate limit passes "
        "unclipped (the static bounds on a vehicle without one, as Odin)",
    )
    runs = parser.add_mutually_exclusive_group()
    runs.add_argument("--no-fa", dest="accommodated", action="store_false", help="only the run without FA")
    studies = "; ".join(
        f"{name}: {', '.join(study.accommodating)}" for name, study in experiments.STUDIES.items()
    )
    runs.add_argument(
        "--compare",
        action="store_true",
        help=f"with FA through each accommodating allocator of the scenario's vehicle ({studies})",
    )
    parser.add_argument(
        "--duration", type=positive_number, metavar="S", help="seconds (default: the paper's)"
    )
    parser.add_argument("--jobs", type=positive_integer, help="worker processes (default: all cores)")
    parser.add_argument("--no-plots", dest="plots", action="store_false", help="skip the figures")
    parser.add_argument("--out", metavar="DIR", required=True, help="output directory")
    parser.epilog = (
        f"--vehicle NAME|FILE: {VEHICLE_FORMAT}; a file needs a [rigid_body] and the scenario's DOFs "
        "and thruster count (the Heavy's scenarios: 6 DOF, 8 thrusters)."
    )


@subcommand("simulate", "a Sec. 5 or 6-DOF scenario: time series, metrics, figures", _simulate_arguments)
def simulate(args: argparse.Namespace) -> int:
    """Run one scenario's figure runs on its vehicle; write their CSVs, metrics and figures; print the
    metrics (:mod:`auv_alloc.experiments`, the same path for every vehicle)."""
    from dataclasses import replace

    from auv_alloc import experiments
    from auv_alloc.runs import by_label, simulate_runs
    from benchmarks.markdown import markdown_table
    from plant import vehicles

    chosen = None if args.vehicle is None else load_vehicle(args.vehicle)
    if chosen is not None and chosen.vehicle is None:
        raise UsageError(
            f"--vehicle {args.vehicle}: allocation only (no [rigid_body]); simulate needs a vehicle with a "
            f"rigid body: {', '.join(vehicles.names())} or a vehicle file with [rigid_body]"
        )
    own = None if chosen is None or args.vehicle in vehicles.names() else chosen.vehicle
    with contextlib.ExitStack() as stack:
        if own is not None:  # known by name while its runs are planned and drawn
            stack.enter_context(vehicles.registered(own))
        specs = experiments.figure_runs(
            args.scenario,
            allocator=args.allocator,
            controller=args.controller,
            accommodated=args.accommodated,
            compare=args.compare,
            duration=args.duration,
            rate_box=args.rate_box,
            vehicle=None if chosen is None else chosen.name,
        )
        specs = tuple(
            replace(
                spec,
                vehicle=own or spec.vehicle,  # the Vehicle itself travels to the worker processes
                conditions=args.conditions,
                seed=args.seed,
                fault_knowledge=args.fault_knowledge if spec.accommodating else spec.fault_knowledge,
            )
            for spec in specs
        )
        if args.plots:
            from closedloop import plots  # noqa: F401  (without matplotlib: the install hint, before any work)
        out = output_directory(args.out)
        runs = by_label(specs, simulate_runs(specs, args.jobs, progress=True))
        written = experiments.write_scenario(args.scenario, runs, out, draw=args.plots)
    print(markdown_table(experiments.console_table(args.scenario, runs), digits=3))
    for path in written:
        print(f"wrote {path}")
    return 0


# -- reproduce ---------------------------------------------------------------------------------------------

#: ``--quick``: every run this long [s], and the benchmark on the paper's two demands only.
QUICK_DURATION = 3.0
QUICK_CASES = ("odin/table-*/paper",)


def _reproduce_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", metavar="DIR", required=True, help="output directory")
    parser.add_argument("--jobs", type=positive_integer, help="worker processes (default: all cores)")
    parser.add_argument(
        "--quick",
        action="store_true",
        help=f"{QUICK_DURATION:g} s runs and the paper's two demands (a smoke test, not the paper)",
    )
    parser.add_argument(
        "--campaign",
        action="store_true",
        help="also the BlueROV2 Heavy's 5-seed campaign (576 runs: hours; resumed from "
        "DIR/campaign-heavy/runs; with --quick its 36-run smoke test)",
    )
    parser.add_argument(
        "--estimation",
        action="store_true",
        help="also issue 18's estimation study (5 cases x 5 configs x 5 seeds in the lab tank, 125 runs; "
        "resumed from DIR/estimation/runs; with --quick its 4-run smoke test)",
    )
    parser.add_argument(
        "--no-plots",
        dest="plots",
        action="store_false",
        help="every file but the figures (no PNG; matplotlib is not needed)",
    )


@subcommand(
    "reproduce",
    "the whole paper: Tables 1-2, Figs. 9-15, benchmark; the BlueROV2 Heavy study; index",
    _reproduce_arguments,
)
def reproduce(args: argparse.Namespace) -> int:
    """Everything :func:`auv_alloc.experiments.reproduce` writes, listed, ``index.md`` last."""
    out = output_directory(args.out)  # before the heavy imports: a bad --out fails at once
    if args.plots:
        from closedloop import plots  # noqa: F401  (without matplotlib: the install hint, before any work)
    from auv_alloc import experiments

    result = experiments.reproduce(
        out,
        jobs=args.jobs,
        duration=QUICK_DURATION if args.quick else None,
        case_patterns=QUICK_CASES if args.quick else None,
        progress=True,
        campaign=args.campaign,
        estimation=args.estimation,
        draw=args.plots,
    )
    for path in result.files:
        print(f"wrote {path}")
    print(f"{len(result.files)} files in {result.seconds:.1f} s; start at {result.files[-1]}")
    return 0


# -- campaign ----------------------------------------------------------------------------------------------

#: Measured wall time of the default grid (144 runs: 82 s on 2 idle cores, 255 s on busy ones), for --help.
CAMPAIGN_MINUTES = "about 1.5 minutes on 2 idle cores"


def _campaign_arguments(parser: argparse.ArgumentParser) -> None:
    from benchmarks import campaign
    from closedloop import conditions, scenarios

    parser.add_argument("--out", metavar="DIR", required=True, help="output directory (runs/ is resumed)")
    parser.add_argument("--jobs", type=positive_integer, help="worker processes (default: all cores)")
    parser.add_argument(
        "--scheduler", metavar="ADDR", help="Dask distributed scheduler, e.g. tcp://host:8786 (extra: [dask])"
    )
    parser.add_argument(
        "--quick", action="store_true", help="6 s runs, T_m 80 and 200 N, 2 seeds: a smoke test (18 runs)"
    )
    parser.add_argument(
        "--heavy",
        action="store_true",
        help="the BlueROV2 Heavy's grid: helix, helix-fast, lawnmower, station-keeping x ideal, lab-tank, "
        "harbour x fault knowledge true, estimated, none x linf, qp, hybrid, pinv x --seeds seeds "
        "(576 runs at 5 seeds, one seed under ideal but for hybrid; --quick: 36 five-second helices); "
        "--dt and --duration apply",
    )
    parser.add_argument("--scenario", choices=scenarios.names(), default="circle", help="default circle")
    parser.add_argument(
        "--conditions",
        nargs="+",
        choices=conditions.names(),
        default=["ideal", "lab-tank"],
        help="presets (default: ideal lab-tank)",
    )
    parser.add_argument(
        "--seeds", type=positive_integer, default=5, help="seeds per non-ideal preset (default 5)"
    )
    parser.add_argument(
        "--thrusts",
        nargs="+",
        type=positive_number,
        metavar="N",
        default=list(campaign.THRUSTS),
        help=f"thrust limits T_m [N] (default {' '.join(f'{t:g}' for t in campaign.THRUSTS)})",
    )
    parser.add_argument(
        "--allocators", nargs="+", metavar="NAME", default=["linf"], help="with FA (default linf)"
    )
    parser.add_argument(
        "--knowledge",
        nargs="+",
        choices=("true", "estimated"),
        default=["true", "estimated"],
        help="fault knowledge with FA (default both); each cell also runs "
        f"{campaign.BLIND_ALLOCATOR} without FA",
    )
    parser.add_argument("--dt", type=positive_number, default=0.01, help="control step [s] (default 0.01)")
    parser.add_argument(
        "--duration", type=positive_number, metavar="S", help="seconds (default: the scenario's)"
    )
    parser.add_argument("--no-plots", dest="plots", action="store_false", help="skip the figures")
    parser.epilog = (
        f"The default grid (144 runs) takes {CAMPAIGN_MINUTES}; a rerun skips the runs in DIR/runs."
    )


@subcommand(
    "campaign",
    "closed-loop claims as distributions: conditions x seeds x T_m x allocators",
    _campaign_arguments,
)
def campaign(args: argparse.Namespace) -> int:
    """Run (or resume) a campaign grid; write its tables and figures; print the ratio summary."""
    check_names(args.allocators)
    out = output_directory(args.out)
    from benchmarks import campaign as campaigns
    from benchmarks import runner

    if args.scheduler is not None:
        runner.require_dask()  # the install hint before any work

    if args.plots:
        from benchmarks import campaign_plots  # noqa: F401  (without matplotlib: the hint, before any work)
    if args.heavy:
        runs = (
            campaigns.heavy_quick_grid()
            if args.quick
            else campaigns.heavy_grid(seeds=args.seeds, dt=args.dt, duration=args.duration)
        )
    elif args.quick:
        runs = campaigns.quick_grid()
    else:
        runs = campaigns.grid(
            args.scenario,
            args.conditions,
            args.seeds,
            args.thrusts,
            args.allocators,
            args.knowledge,
            dt=args.dt,
            duration=args.duration,
        )
    done = campaigns.run_campaign(runs, out, jobs=args.jobs, scheduler=args.scheduler, progress=True)
    written = campaigns.write_campaign(done, out, draw=args.plots)
    print(campaigns.campaign_markdown(done.results))
    for path in written:
        print(f"wrote {path}")
    print(
        f"{len(done.results)} runs, {done.computed} computed, {done.reused} reused, "
        f"wall time {done.seconds:.1f} s"
    )
    return 0


# -- vehicle show ------------------------------------------------------------------------------------------


def _vehicle_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("action", choices=("show",), help="show: print what was read")
    parser.add_argument("source", metavar="NAME|FILE", help=VEHICLE_FORMAT)


@subcommand(
    "vehicle", "read a vehicle (name or file) and print its B, bounds and attainable set", _vehicle_arguments
)
def vehicle_show(args: argparse.Namespace) -> int:
    """What ``auv-alloc vehicle show NAME|FILE`` prints: the vehicle's B, bounds, force scale, the facet
    count of its attainable set and how far that set reaches along each axis, healthy and with the worst
    single dead thruster (the margins, in normalised units: 1 is the axis's full force of Eq. 11)."""
    import numpy as np
    import pandas as pd

    import allocators
    from benchmarks.markdown import markdown_table

    vehicle = load_vehicle(args.source)
    lower, upper = vehicle.bounds
    m = vehicle.effectiveness.shape[1]
    kind = "allocation only (no [rigid_body])" if vehicle.allocation_only else "simulatable (rigid body)"
    print(f"vehicle    {vehicle.name}: {vehicle.description or '(no description)'}")
    print(f"source     {vehicle.source}")
    print(f"model      {kind}; {len(vehicle.axes)} DOF ({', '.join(vehicle.axes)}) x {m} thrusters")
    if vehicle.thrusters is not None:
        model = vehicle.thrusters.model
        rate = "none" if math.isinf(model.rate_limit) else f"{model.rate_limit:g} /s"
        print(
            f"thrusters  {model.forward_max:g} N forward, {model.reverse_max:g} N reverse, lag "
            f"{model.time_constant:g} s, rate limit {rate}, dead band {model.dead_band:g}"
        )
    if vehicle.vehicle is not None:
        scale = ", ".join(
            f"{a} {f:.4g}" for a, f in zip(vehicle.axes, vehicle.vehicle.force_scale, strict=True)
        )
        print(f"force      per normalised unit: {scale} (N, N m)")
    print(f"B          ({vehicle.effectiveness.shape[0]}, {m}), rows normalised as Eq. 12:")
    with np.printoptions(precision=4, suppress=True, linewidth=110):
        for axis, row in zip(vehicle.axes, vehicle.effectiveness, strict=True):
            print(f"  {axis}  {row}")
        print(f"bounds     lower {lower}\n           upper {upper}")
    healthy = allocators.attainable(vehicle.effectiveness, None, vehicle.bounds)
    facets = (
        "more than MAX_FACETS (gauged by LP)" if healthy.facets is None else healthy.facets.normals.shape[0]
    )
    print(f"facets     {facets} (attainable set, healthy)")
    directions = np.vstack([np.eye(len(vehicle.axes)), -np.eye(len(vehicle.axes))])
    dead = [
        allocators.attainable(vehicle.effectiveness, np.where(np.arange(m) == i, 0.0, 1.0), vehicle.bounds)
        for i in range(m)
    ]
    reach = 1.0 / np.asarray(healthy.gauge(directions))
    worst = np.min([1.0 / np.asarray(one.gauge(directions)) for one in dead], axis=0)
    k = len(vehicle.axes)
    rows = [
        {"axis": axis, "+ healthy": reach[j], "- healthy": reach[k + j], "+ one dead (worst)": worst[j],
         "- one dead (worst)": worst[k + j]}
        for j, axis in enumerate(vehicle.axes)
    ]  # fmt: skip
    print("attainable margins: the largest demand along each axis that some thrust within the bounds meets")
    print(markdown_table(pd.DataFrame(rows), digits=3))
    return 0


# -- entry point ---------------------------------------------------------------------------------------------


# -- compare-firmware / export -------------------------------------------------------------------------------


def _vehicle_argument(parser: argparse.ArgumentParser) -> None:
    _vehicle_option(parser, required=True)


def firmware_layout(text: str) -> FirmwareLayout:
    """``--vehicle NAME|FILE`` as ``auv_alloc.firmware`` compares and exports it."""
    from auv_alloc import firmware

    if text in firmware.names():
        return firmware.layout(text)
    return firmware.described(load_vehicle(text))


#: The most demands ``compare-firmware`` draws (a choice: 1e7 rows of 6 DOFs and 8 thrusters need ~2 GB).
MAX_DEMANDS = 10_000_000


def demand_count(text: str) -> int:
    """An integer from 1 to :data:`MAX_DEMANDS` (``compare-firmware --demands``)."""
    value = positive_integer(text)
    if value > MAX_DEMANDS:
        raise argparse.ArgumentTypeError(f"expected at most {MAX_DEMANDS}, got {text.strip()!r}")
    return value


def _compare_firmware_arguments(parser: argparse.ArgumentParser) -> None:
    _vehicle_argument(parser)
    parser.add_argument(
        "--demands", type=demand_count, default=20_000, help="demands drawn, up to 1e7 (default 20000)"
    )
    parser.add_argument(
        "--seed", type=non_negative_integer, default=0, help="seed of the demands (default 0)"
    )
    parser.add_argument(
        "--out", metavar="DIR", help="also write DIR/firmware_loss.csv and firmware_slices.png"
    )


@subcommand(
    "compare-firmware", "What ArduSub's and PX4's mixers lose on a vehicle", _compare_firmware_arguments
)
def compare_firmware(args: argparse.Namespace) -> int:
    """Print the scores of :func:`auv_alloc.firmware.compare`; with ``--out`` write them and the figure."""
    from auv_alloc import firmware

    spec = firmware_layout(args.vehicle)
    out = None if args.out is None else output_directory(args.out)
    comparison = firmware.compare(spec, args.demands, args.seed)
    print(comparison.describe())
    print(comparison.table.to_string(float_format=lambda value: f"{value:.3f}"))
    if out is not None:
        table_path, figure_path = out / "firmware_loss.csv", out / "firmware_slices.png"
        comparison.table.to_csv(table_path)
        firmware.figure(spec).savefig(figure_path, dpi=120)
        print(f"wrote {table_path}\nwrote {figure_path}")
    return 0


def _export_arguments(parser: argparse.ArgumentParser) -> None:
    _vehicle_argument(parser)
    parser.add_argument("--allocator", default="linf", help="the allocator to export (--format c: linf)")
    parser.add_argument("--format", required=True, choices=("c", "px4-params", "ardusub-lua"), dest="format")
    parser.add_argument("--out", metavar="DIR", required=True, help="the directory to write into")


@subcommand(
    "export",
    "Put an allocator on the vehicle: C99 tables, PX4 parameters or a factor script",
    _export_arguments,
)
def export_vehicle(args: argparse.Namespace) -> int:
    """Write the files of ``--format`` for ``--vehicle`` and say what each is for."""
    from auv_alloc import export

    if args.format == "c" and args.allocator != "linf":
        raise UsageError(f"--allocator {args.allocator}: only linf has an explicit map to export as C")
    vehicle = load_vehicle(args.vehicle)
    if args.format == "px4-params" and vehicle.thrusters is None:
        raise UsageError(
            f"--vehicle {args.vehicle}: ArduSub's frames have factor tables, not the geometry PX4 needs"
        )
    spec = firmware_layout(args.vehicle)
    out = output_directory(args.out)
    stem = spec.name.replace("-", "_")
    if args.format == "c":
        flat = export.flatten(spec.effectiveness, spec.bounds)
        files: dict[str, str] = {}
        variants: tuple[tuple[export.Precision, str], ...] = (("double", "f64"), ("float", "f32"))
        for precision, suffix in variants:
            prefix = f"{stem}_linf_{suffix}"
            files |= export.c_files(flat, prefix, precision)
            files[f"{prefix}_harness.c"] = export.harness(prefix, flat, precision)
            print(f"{prefix}: tables {flat.table_bytes(precision)} bytes")
        operations = ", ".join(f"{count} {name}" for name, count in flat.operations().items())
        _, levels, planes = flat.worst_path()
        print(f"worst case per call: {operations} ({levels} levels, {planes} planes on the costliest path)")
        print(
            f"build the test harness: gcc -std=c99 -O2 -o harness {stem}_linf_f64_harness.c {stem}_linf_f64.c"
        )
    elif args.format == "px4-params":
        assert vehicle.thrusters is not None  # checked above
        files = {f"{stem}.params": export.px4_params(vehicle.thrusters, spec.name)}
    else:
        from allocators.ardusub import derived_factors

        table = derived_factors(spec.effectiveness) if spec.factors is None else spec.factors
        files = {f"{stem}.lua": export.ardusub_lua(export.ardusub_factors(table, spec.axes), spec.name)}
    for path in export.write(files, out):
        print(f"wrote {path}")
    return 0


def _version() -> str:
    from auv_alloc import __version__

    return __version__


def build_parser(argv: Sequence[str] = ()) -> argparse.ArgumentParser:
    """The parser; only the subcommand named in ``argv`` (if any) gets its own arguments, built lazily."""
    parser = _Parser(prog="auv-alloc", description=DESCRIPTION)
    parser.add_argument("--debug", action="store_true", help="show tracebacks")
    parser.add_argument("--version", action="version", version=f"auv-alloc {_version()}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    chosen = next((token for token in argv if token in SUBCOMMANDS), None)
    for command in SUBCOMMANDS.values():
        child = sub.add_parser(command.name, help=command.help, description=command.help)
        child.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help="show tracebacks")
        if command.name == chosen:
            command.arguments(child)
        child.set_defaults(run=command.run)
    return parser


#: Exceptions that are the user's to fix, reported in one line without a traceback; the allocators'
#: input errors are ValueErrors (``UnknownAllocatorError`` also a KeyError).
EXPECTED_ERRORS: tuple[type[BaseException], ...] = (ImportError, OSError, ValueError, KeyError)


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``auv-alloc`` on ``argv`` (default: ``sys.argv[1:]``); returns the exit code."""
    tokens = _numbers_stay_values(sys.argv[1:] if argv is None else argv)
    try:
        args = build_parser(tokens).parse_args(tokens)
    except UsageError as exc:
        print(str(exc), file=sys.stderr)
        return 2
    except ImportError as exc:  # a subcommand's arguments need a missing extra
        if "--debug" in tokens:
            raise
        chosen = next((token for token in tokens if token in SUBCOMMANDS), "")
        print(f"auv-alloc {chosen}: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 1
    try:
        return int(args.run(args))
    except KeyboardInterrupt:
        if args.debug:
            raise
        print(f"auv-alloc {args.command}: interrupted (bench: --resume continues)", file=sys.stderr)
        return 130
    except Exception as exc:
        if args.debug or not isinstance(exc, EXPECTED_ERRORS):
            raise
        text = exc.args[0] if isinstance(exc, KeyError) and exc.args else str(exc)
        print(f"auv-alloc {args.command}: error: {' '.join(str(text).split())}", file=sys.stderr)
        return 2 if isinstance(exc, UsageError) else 1


if __name__ == "__main__":
    sys.exit(main())
