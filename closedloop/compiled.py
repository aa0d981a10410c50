"""The model the estimators believe, compiled once per run: rhs, one RK4 step and d rhs / d state.

The observer (:mod:`closedloop.navigation`) re-runs its model over the last d / dt steps whenever a
late reading arrives (about 1.25 extra RK4 steps per control step under ``harbour``: the USBL's 0.3 s,
the DVL's 50 ms and the depth sensor's 20 ms), linearises it once per step, and the fault estimator
(:mod:`estimation.faults`) evaluates its drift once per step. The Heavy's numpy right-hand side, and
a CasADi Function called with numpy arguments (most of its cost the conversion of the arguments), made
these model calls most of the cost of a harbour run (``python -m benchmarks.closedloop_speed
conditions`` measures it). :class:`CompiledModel` evaluates the same expressions (the vehicle's own
:meth:`plant.vehicles.Vehicle.casadi_rhs`, built from the same equations as its numpy ``rhs``, and
CasADi's exact Jacobian of it) as CasADi SX Functions in place, through ``Function.buffer`` (no
argument conversion). The RK4 step is :func:`plant.integrators.rk4_step`
itself, written over SX. They agree with the numpy right-hand side to rounding (``tests/test_compiled.py``:
1e-12 relative on random states); a run through them agrees with the numpy model's run to 1e-9 relative.

**Machine code.** CasADi evaluates an SX Function on its virtual machine, one instruction per operation
(the Heavy's RK4 step is about a thousand). Where a C compiler is at hand (``$CC``, else ``cc``), each
Function is also written out as C by CasADi's own ``CodeGenerator``, compiled once into a shared library
and loaded with ``casadi.external`` (:func:`machine_code`): the same operations in the same order,
without the interpreter's dispatch per operation. The C is compiled with ``-O2 -ffp-contract=off`` (no fused
multiply-adds, no ``-ffast-math``: IEEE arithmetic, one rounding per operation as on the virtual
machine), so the results are the virtual machine's to the bit (``tests/test_compiled.py``). The
libraries are cached on disk under the SHA-256 of their C source and flags, in ``$AUV_ALLOC_CACHE`` or
else ``$XDG_CACHE_HOME/auv-alloc`` (``~/.cache/auv-alloc``), so a model is compiled once per machine;
a library is written to a temporary file and renamed into place, so parallel runs never load a half
written one. Without a compiler, or if compiling fails, the virtual machine runs, with the same numbers
(``CompiledModel.native`` says which).

Without the optional ``casadi`` extra the model falls back to the vehicle's numpy ``rhs``, RK4 over it
and :meth:`~plant.vehicles.Vehicle.jacobian`.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
from collections.abc import Callable
from dataclasses import replace
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from estimation.observer import numerical_jacobian
from plant.environment import Water
from plant.integrators import rk4_step
from plant.optional import casadi
from plant.rigid_body import RigidBodyParameters, check_pitch, fossen_6dof
from plant.vehicles import Vehicle

#: Water without current, external force or quadratic damping (the observer's model).
STILL_WATER = Water()


#: The C compiler's flags for :func:`machine_code`: optimised, but IEEE arithmetic with one rounding per
#: operation (no fused multiply-add contraction, no fast-math), as CasADi's virtual machine computes.
NATIVE_FLAGS = ("-O2", "-ffp-contract=off", "-fPIC", "-shared")
#: The libraries loaded in this process, by file: each is loaded once.
_LOADED: dict[Path, Any] = {}


def cache_directory() -> Path:
    """Where :func:`machine_code` keeps its libraries: ``$AUV_ALLOC_CACHE``, else
    ``$XDG_CACHE_HOME/auv-alloc`` (``~/.cache/auv-alloc``)."""
    chosen = os.environ.get("AUV_ALLOC_CACHE")
    if chosen:
        return Path(chosen)
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "auv-alloc"


def machine_code(function: Any) -> Any:
    """``function`` (a CasADi Function) as machine code: its C from CasADi's ``CodeGenerator``, compiled
    into a shared library cached on disk under the hash of that C and the flags (module docstring), and
    loaded with ``casadi.external``. The same Function on CasADi's virtual machine where no C compiler
    is found or compiling fails: the same numbers, slower."""
    ca = casadi()
    compiler = shutil.which(os.environ.get("CC", "cc"))
    if compiler is None:
        return function
    name = function.name()
    generator = ca.CodeGenerator(f"{name}.c", {"with_header": False})
    generator.add(function)
    source = generator.dump()
    key = hashlib.sha256("\0".join((source, compiler, *NATIVE_FLAGS)).encode()).hexdigest()[:24]
    library = cache_directory() / f"{name}-{key}.so"
    if library not in _LOADED:
        try:
            if not library.exists():
                _compile(compiler, source, library)
            _LOADED[library] = ca.external(name, str(library))
        except (OSError, subprocess.SubprocessError, RuntimeError):
            return function
    return _LOADED[library]


def _compile(compiler: str, source: str, library: Path) -> None:
    """Compile ``source`` into ``library`` through a temporary file renamed into place (atomic)."""
    library.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=library.parent) as work:
        c_file, built = Path(work) / f"{library.stem}.c", Path(work) / library.name
        c_file.write_text(source)
        subprocess.run(
            [compiler, *NATIVE_FLAGS, str(c_file), "-o", str(built)],
            check=True,
            capture_output=True,
            timeout=300,
        )
        os.replace(built, library)


class _InPlace:
    """A CasADi Function of (state, tau), dense vectors, evaluated through its buffer into one dense
    output."""

    def __init__(self, function: Any, sizes: tuple[int, int], shape: tuple[int, ...]) -> None:
        self._state, self._tau = np.zeros(sizes[0]), np.zeros(sizes[1])
        self._result = np.zeros(int(np.prod(shape)))
        # CasADi writes column-major: a matrix result is read as the transpose of its (columns, rows)
        self._matrix = shape[::-1] if len(shape) == 2 else None
        buffer, self._trigger = function.buffer()
        buffer.set_arg(0, self._state.data)
        buffer.set_arg(1, self._tau.data)
        buffer.set_res(0, self._result.data)
        self._buffer = buffer  # keeps the buffer (and the views into our arrays) alive

    def __call__(self, state: np.ndarray, tau: np.ndarray) -> np.ndarray:
        self._state[:] = state
        self._tau[:] = tau
        self._trigger()
        if self._matrix is None:
            return self._result.copy()
        return self._result.reshape(self._matrix).T.copy()


class CompiledModel:
    """``rhs``, ``step`` (RK4 over ``dt``) and ``jacobian`` of ``vehicle`` (module docstring).

    Parameters
    ----------
    vehicle : Vehicle
        The believed vehicle.
    dt : float
        The step of :meth:`step`.
    current : bool
        False: the vehicle in still water, functions of the state [eta; nu]. True: in a horizontal
        current (V_x, V_y) (inertial, m/s) through the relative velocity
        (:meth:`plant.vehicles.Vehicle.rhs` with :class:`plant.environment.Water`), functions of
        [eta; nu; V_x; V_y] returning [eta; nu]' (the observer's model with a current state,
        ``closedloop.navigation``); the Jacobian then has the current's two columns too. Compiled for
        6 DOF; Odin's relative-velocity model (``plant.environment.rhs_in_water``) is numpy only, so
        for it the numpy fallback is used, with a central-difference Jacobian.
    water : Water
        With ``current``: the rest of the water (external force, damping shape) the model moves in; its
        own ``current`` is ignored (the state's last two entries are the current). The plant steps
        through this (:class:`closedloop.real_plant.ConditionedPlant`), the observer with still water's
        defaults.
    native : bool
        Run the CasADi Functions as machine code (:func:`machine_code`, module docstring) rather than
        on CasADi's virtual machine: the same numbers. Once the functions are built (on first use),
        ``native`` says whether they are machine code (False where no compiler worked).
    """

    def __init__(
        self,
        vehicle: Vehicle,
        dt: float,
        *,
        current: bool = False,
        water: Water = STILL_WATER,
        native: bool = True,
    ) -> None:
        self.vehicle = vehicle
        self.dt = float(dt)
        self.current = current
        self.water = water
        self.native = native
        self._pitch = vehicle.dofs == 6

    @cached_property
    def _functions(self) -> tuple[Callable[..., np.ndarray], ...]:
        """(rhs, step, jacobian), built on first use (a run that never estimates pays nothing)."""
        vehicle, n, k = self.vehicle, 2 * self.vehicle.dofs, self.vehicle.dofs
        if not self.compiled:
            rhs = self._numpy_rhs
            return (
                rhs,
                lambda z, tau: rk4_step(lambda s: rhs(np.concatenate([s, z[n:]]), tau), z[:n], self.dt),
                vehicle.jacobian if not self.current else lambda z, tau: numerical_jacobian(rhs, z, tau),
            )
        ca = casadi()
        size = n + 2 if self.current else n
        model, tau = ca.SX.sym("state", size), ca.SX.sym("tau", k)
        f: Any
        if self.current:
            parameters = vehicle.parameters
            assert isinstance(parameters, RigidBodyParameters)  # compiled only in 6 DOF (see compiled)
            water: Any = replace(self.water, current=(model[n], model[n + 1]))  # SX: generic equations

            def in_current(state: Any, force: Any) -> Any:
                return ca.vertcat(
                    *fossen_6dof(
                        ca.vertsplit(state),
                        ca.vertsplit(force),
                        parameters,
                        ca.cos,
                        ca.sin,
                        ca.fabs,
                        water,
                        vehicle.reference_speed,
                    )
                )

            f = in_current
        else:
            f = vehicle.casadi_rhs()
        derivative = f(model[:n], tau)
        following = rk4_step(lambda s: f(s, tau), model[:n], self.dt)
        jacobian = ca.densify(ca.jacobian(derivative, model))
        functions = (
            ca.Function("rhs", [model, tau], [derivative]),
            ca.Function("rk4", [model, tau], [following]),
            ca.Function("jacobian", [model, tau], [jacobian]),
        )
        if self.native:
            functions = tuple(machine_code(function) for function in functions)
            self.native = all(function.class_name() == "External" for function in functions)
        return (
            _InPlace(functions[0], (size, k), (n,)),
            _InPlace(functions[1], (size, k), (n,)),
            _InPlace(functions[2], (size, k), (n, size)),
        )

    def _numpy_rhs(self, model: np.ndarray, tau: np.ndarray) -> np.ndarray:
        n = 2 * self.vehicle.dofs
        if not self.current:
            return self.vehicle.rhs(model, tau)
        water = replace(self.water, current=(float(model[n]), float(model[n + 1])))
        return self.vehicle.rhs(model[:n], tau, water)

    @cached_property
    def compiled(self) -> bool:
        """True when the CasADi Functions are used (False: the numpy fallback: no ``casadi``, or Odin in
        a current)."""
        if self.current and self.vehicle.dofs != 6:
            return False
        try:
            casadi()
        except ImportError:
            return False
        return True

    def _checked(self, state: np.ndarray) -> None:
        if self._pitch:
            check_pitch(float(state[4]))

    def rhs(self, state: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """d [eta; nu] / dt at (state, tau), as :meth:`plant.vehicles.Vehicle.rhs`; ``state`` is [eta; nu],
        or [eta; nu; V_x; V_y] with ``current``."""
        self._checked(state)
        return self._functions[0](state, tau)

    def step(self, state: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """[eta; nu] after one RK4 step of :meth:`rhs` over ``dt`` with ``tau`` (and the current) held."""
        self._checked(state)
        return self._functions[1](state, tau)

    def jacobian(self, state: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """d rhs / d state at (state, tau): (n, n), or (n, n + 2) with ``current``."""
        self._checked(state)
        return self._functions[2](state, tau)
