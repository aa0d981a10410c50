"""The vehicles the project knows by name: ``names()`` and ``get(name)``.

>>> from plant import vehicles
>>> vehicles.names()
['odin', 'bluerov2-heavy']
>>> vehicles.get("bluerov2-heavy").effectiveness.shape
(6, 8)
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import replace

from plant.parameters import OdinParameters
from plant.rigid_body import RigidBodyParameters
from plant.vehicles.base import Vehicle
from plant.vehicles.bluerov2_heavy import BLUEROV2_HEAVY, bluerov2_heavy
from plant.vehicles.odin import odin

_BUILDERS: dict[str, Callable[..., Vehicle]] = {"odin": odin, "bluerov2-heavy": bluerov2_heavy}
#: Vehicles known by name for a while (:func:`registered`), e.g. one read from a vehicle file.
_REGISTERED: dict[str, Vehicle] = {}


class UnknownVehicleError(KeyError):
    """A vehicle name the registry does not know; the message lists the known ones."""

    def __str__(self) -> str:  # KeyError would print the message with quotes
        return str(self.args[0])


def names() -> list[str]:
    """Every registered vehicle name."""
    return list(_BUILDERS)


def get(name: str | Vehicle) -> Vehicle:
    """The vehicle registered as ``name`` (a :class:`Vehicle` passes through).

    Raises
    ------
    UnknownVehicleError
        If ``name`` is not registered (a ``KeyError``).
    """
    if isinstance(name, Vehicle):
        return name
    if name in _REGISTERED:
        return _REGISTERED[name]
    if name not in _BUILDERS:
        valid = ", ".join([*_BUILDERS, *_REGISTERED])
        raise UnknownVehicleError(f"unknown vehicle {name!r}; valid names: {valid}")
    return _BUILDERS[name]()


@contextmanager
def registered(vehicle: Vehicle) -> Iterator[Vehicle]:
    """Within the ``with`` block, ``get(vehicle.name)`` is ``vehicle`` (in this process only): what lets
    code that looks a run's vehicle up by name (figures, tables) find one read from a vehicle file.

    Raises
    ------
    ValueError
        If ``vehicle.name`` is a built-in name or already registered.
    """
    if vehicle.name in _BUILDERS or vehicle.name in _REGISTERED:
        raise ValueError(f"vehicle name {vehicle.name!r} is taken ({', '.join([*_BUILDERS, *_REGISTERED])})")
    _REGISTERED[vehicle.name] = vehicle
    try:
        yield vehicle
    finally:
        del _REGISTERED[vehicle.name]


def with_parameters(vehicle: Vehicle, parameters: OdinParameters | RigidBodyParameters) -> Vehicle:
    """``vehicle`` with other model ``parameters``: rebuilt by its builder if it is a registered vehicle
    (Odin's thrust matrix follows its arm R_z and T_m), else the same thrusters with ``parameters``.

    Raises
    ------
    TypeError
        If ``parameters`` are not of the vehicle's kind (OdinParameters for 3 DOF,
        RigidBodyParameters for 6).
    """
    expected = OdinParameters if vehicle.dofs == 3 else RigidBodyParameters
    if not isinstance(parameters, expected):
        raise TypeError(
            f"vehicle {vehicle.name!r} has {vehicle.dofs} DOFs and needs {expected.__name__}, "
            f"got {type(parameters).__name__}"
        )
    if parameters is vehicle.parameters:
        return vehicle
    if vehicle.name in _BUILDERS:
        return replace(_BUILDERS[vehicle.name](parameters), reference_speed=vehicle.reference_speed)
    return replace(vehicle, parameters=parameters)


__all__ = [
    "BLUEROV2_HEAVY",
    "UnknownVehicleError",
    "Vehicle",
    "bluerov2_heavy",
    "get",
    "names",
    "odin",
    "registered",
    "with_parameters",
]
