"""The vehicle file: an own vehicle as TOML, read (:func:`load`, :func:`loads`) and written (:func:`dumps`).

Format 1 (every length in metres, force in newtons, body frame x forward, y starboard, z down, the
frame of ``plant.thruster_set``)::

    format = 1                          # required: this format's version
    name = "my-rov"                     # required: lower-case letters, digits and -, not a built-in name
    description = "what it is, sources" # optional
    axes = ["X", "Y", "Z", "K", "M", "N"]   # optional: the DOFs to allocate (default all six)

    [thruster_model]                    # one model every thruster shares (plant.thruster_dynamics)
    dynamics = "lag"                    # "none" (default), "lag" or "t200"
    forward_max = 51.5                  # N, the unit of normalised thrust   (not with "t200")
    reverse_max = 40.2                  # N, a magnitude                     (not with "t200")
    time_constant = 0.02                # s, the first-order lag             ("lag" only, required there)
    rate_limit = 10.0                   # 1/s, optional (default none)       (not with "t200")
    dead_band = 0.0                     # normalised, optional (default 0)   (not with "t200")
    # dynamics = "t200": Blue Robotics' T200 (plant.t200.t200) with
    # voltage = 16.0 (12 to 20 V, default 16) and t200_lag = "identified" (default) or "conservative"

    [[thrusters]]                       # one table per thruster, in the allocator's order
    name = "bow-starboard-h"            # optional
    position = [0.156, 0.111, 0.085]    # m
    axis = [-1.0, 1.0, 0.0]             # the direction of forward thrust, normalised on reading
    moment_ratio = 0.0                  # optional: the propeller's reaction torque ratio [m], PX4's KM

    [rigid_body]                        # optional: without it the vehicle is "allocation only"
    mass = 13.5                         # kg          (plant.rigid_body.RigidBodyParameters: every key)
    volume = 0.0134                     # m^3
    inertia = [0.26, 0.23, 0.37]        # kg m^2
    added_mass = [6.36, 7.12, 18.68, 0.189, 0.135, 0.222]
    linear_damping = [13.7, 0.0, 33.0, 0.0, 0.8, 0.0]
    quadratic_damping = [141.0, 217.0, 190.0, 1.19, 0.47, 1.5]
    r_g = [0.0, 0.0, 0.0]               # optional, default 0
    r_b = [0.0, 0.0, -0.01]             # optional, default 0
    gravity = 9.82                      # optional, default 9.81
    water_density = 1028.0              # optional, default 1000
    reference_speed = [0.5, 0.5, 0.5, 0.5, 0.5, 0.5]   # optional (plant.vehicles.Vehicle)

A firmware's frame may stand in place of ``[[thrusters]]``: a ``[frame]`` table with exactly one of
``px4 = "airframe"`` (a PX4 airframe file, its path relative to the vehicle file,
:func:`plant.frames.px4_airframe`; ``[thruster_model]`` optional, default PX4's symmetric CT limits),
``ardusub = "vectored-6dof"`` (a built-in ArduSub frame, :func:`plant.frames.from_ardusub`) or
``ardusub_lua = "script.lua"`` (:func:`plant.frames.from_ardusub_lua`). ArduSub's frames are factor tables
without geometry: allocation only, on the axes the table acts on. A PX4 airframe or an ArduSub script
given directly to :func:`load` (any name not ending in ``.toml``) is read the same way.

Everything is checked before anything is built: each error is a :class:`VehicleFileError` naming the file,
the key (``thrusters[2].axis``) and the valid choices. :func:`resolve` takes a registered vehicle's name,
``ardusub-<frame>`` or a file, the one door the command line uses.
"""

from __future__ import annotations

import math
import re
import tomllib
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from plant import frames, vehicles
from plant.rigid_body import RigidBodyParameters
from plant.t200 import TIME_CONSTANTS, t200
from plant.thruster_dynamics import ThrusterModel
from plant.thruster_set import AXES_6DOF, ThrusterSet, normalised_effectiveness
from plant.vehicles.base import Vehicle

#: The format version this module reads and writes.
FORMAT = 1
#: ``[thruster_model].dynamics``: no lag, a first-order lag, or the T200 preset.
DYNAMICS = ("none", "lag", "t200")
#: The frame keys of ``[frame]``.
FRAME_KEYS = ("px4", "ardusub", "ardusub_lua")
_NAME = re.compile(r"^[a-z0-9][a-z0-9-]*$")
_TOP = ("format", "name", "description", "axes", "thruster_model", "thrusters", "frame", "rigid_body")
_MODEL = ("dynamics", "forward_max", "reverse_max", "time_constant", "rate_limit", "dead_band", "voltage",
          "t200_lag")  # fmt: skip
_THRUSTER = ("name", "position", "axis", "moment_ratio")
_RIGID = (*(f.name for f in fields(RigidBodyParameters) if f.name != "description"), "reference_speed")
_RIGID_REQUIRED = ("mass", "volume", "inertia", "added_mass", "linear_damping", "quadratic_damping")


class VehicleFileError(ValueError):
    """A vehicle file (or name) that cannot be read: the message names the file, the key and the choices."""


@dataclass(frozen=True, eq=False)
class VehicleDescription:
    """What a vehicle file describes: the allocation problem, and the :class:`Vehicle` if it has a body.

    Attributes
    ----------
    name : str
        The file's ``name`` (or the registered name).
    effectiveness : ndarray (k, m)
        B_bar on :attr:`axes`, rows normalised as Eq. 12 (``plant.thruster_set``).
    bounds : (ndarray (m,), ndarray (m,))
        Normalised thrust bounds (lower, upper).
    axes : tuple of str
        The DOFs of B's rows (of X, Y, Z, K, M, N).
    thrusters : ThrusterSet or None
        The geometry and thruster model; ``None`` for an ArduSub factor table.
    vehicle : Vehicle or None
        The simulatable vehicle; ``None`` when the file has no ``[rigid_body]`` ("allocation only").
    source : str
        The file (or name) it came from.
    description : str
        The file's ``description``.
    frame : ArduSubFrame or None
        ArduSub's factor table, when the thrusters are given as one.
    """

    name: str
    effectiveness: np.ndarray = field(repr=False)
    bounds: tuple[np.ndarray, np.ndarray] = field(repr=False)
    axes: tuple[str, ...]
    thrusters: ThrusterSet | None = field(repr=False)
    vehicle: Vehicle | None = field(repr=False)
    source: str
    description: str = ""
    frame: frames.ArduSubFrame | None = field(default=None, repr=False)

    @property
    def allocation_only(self) -> bool:
        """No rigid body: the vehicle can be allocated for and benchmarked, not simulated."""
        return self.vehicle is None


# -- reading ---------------------------------------------------------------------------------------------


def _fail(where: str, message: str) -> VehicleFileError:
    return VehicleFileError(f"{where}: {message}")


def _check_keys(table: dict[str, Any], valid: tuple[str, ...], where: str, label: str) -> None:
    unknown = sorted(set(table) - set(valid))
    if unknown:
        raise _fail(where, f"unknown key {label}{unknown[0]}; valid keys: {', '.join(valid)}")


def _table(data: dict[str, Any], key: str, where: str) -> dict[str, Any] | None:
    value = data.get(key)
    if value is not None and not isinstance(value, dict):
        raise _fail(where, f"{key} must be a table ([{key}]), got {type(value).__name__}")
    return value


def _number(value: Any, where: str, key: str, *, positive: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise _fail(where, f"{key} must be a finite number, got {value!r}")
    if positive and not value > 0.0:
        raise _fail(where, f"{key} must be positive, got {value!r}")
    return float(value)


def _vector(value: Any, size: int, where: str, key: str) -> tuple[float, ...]:
    if not isinstance(value, list) or len(value) != size:
        raise _fail(where, f"{key} must be a list of {size} numbers, got {value!r}")
    return tuple(_number(x, where, f"{key}[{i}]") for i, x in enumerate(value))


def _model(table: dict[str, Any] | None, where: str) -> ThrusterModel | None:
    """``[thruster_model]`` as a ThrusterModel (``None`` if absent)."""
    if table is None:
        return None
    _check_keys(table, _MODEL, where, "thruster_model.")
    dynamics = table.get("dynamics", "none")
    if dynamics not in DYNAMICS:
        raise _fail(where, f"thruster_model.dynamics {dynamics!r}; valid choices: {', '.join(DYNAMICS)}")
    allowed = {
        "none": ("forward_max", "reverse_max", "rate_limit", "dead_band"),
        "lag": ("forward_max", "reverse_max", "time_constant", "rate_limit", "dead_band"),
        "t200": ("voltage", "t200_lag"),
    }[dynamics]
    extra = sorted(set(table) - {"dynamics", *allowed})
    if extra:
        raise _fail(
            where, f"thruster_model.{extra[0]} does not go with dynamics = {dynamics!r} (which takes "
            f"{', '.join(allowed)})",
        )  # fmt: skip
    if dynamics == "t200":
        lag = table.get("t200_lag", "identified")
        if lag not in TIME_CONSTANTS:
            raise _fail(where, f"thruster_model.t200_lag {lag!r}; valid choices: {', '.join(TIME_CONSTANTS)}")
        voltage = _number(table.get("voltage", 16.0), where, "thruster_model.voltage")
        try:
            return t200(voltage, lag)
        except ValueError as exc:
            raise _fail(where, f"thruster_model.voltage: {exc}") from None
    for key in ("forward_max", "reverse_max") + (("time_constant",) if dynamics == "lag" else ()):
        if key not in table:
            raise _fail(where, f"thruster_model.{key} is required with dynamics = {dynamics!r}")
    values = {key: _number(table[key], where, f"thruster_model.{key}") for key in allowed if key in table}
    try:
        return ThrusterModel(**values)
    except ValueError as exc:
        raise _fail(where, f"thruster_model: {exc}") from None


def _thrusters(rows: Any, model: ThrusterModel, where: str) -> ThrusterSet:
    if not isinstance(rows, list) or not rows or not all(isinstance(row, dict) for row in rows):
        raise _fail(where, "thrusters must be one or more [[thrusters]] tables")
    positions, directions, ratios, names = [], [], [], []
    for i, row in enumerate(rows):
        label = f"thrusters[{i}]"
        _check_keys(row, _THRUSTER, where, f"{label}.")
        for key in ("position", "axis"):
            if key not in row:
                raise _fail(where, f"{label}.{key} is required")
        positions.append(_vector(row["position"], 3, where, f"{label}.position"))
        axis = _vector(row["axis"], 3, where, f"{label}.axis")
        if not any(axis):
            raise _fail(where, f"{label}.axis is zero; it must give the direction of forward thrust")
        directions.append(axis)
        ratios.append(_number(row.get("moment_ratio", 0.0), where, f"{label}.moment_ratio"))
        name = row.get("name", f"thruster{i + 1}")
        if not isinstance(name, str):
            raise _fail(where, f"{label}.name must be a string, got {name!r}")
        names.append(name)
    return ThrusterSet(np.array(positions), np.array(directions), model, np.array(ratios), tuple(names))


def _frame(
    table: dict[str, Any], model: ThrusterModel | None, base: Path, where: str
) -> ThrusterSet | frames.Px4Airframe | frames.ArduSubFrame:
    _check_keys(table, FRAME_KEYS, where, "frame.")
    if len(table) != 1:
        raise _fail(where, f"[frame] needs exactly one of {', '.join(FRAME_KEYS)}, got {sorted(table)}")
    [(key, value)] = table.items()
    if not isinstance(value, str):
        raise _fail(where, f"frame.{key} must be a string, got {value!r}")
    if key == "ardusub":
        if value not in frames.ARDUSUB_FRAMES:
            raise _fail(where, f"frame.ardusub {value!r}; valid choices: {', '.join(frames.ARDUSUB_FRAMES)}")
        return frames.from_ardusub(value)
    path = base / value
    try:
        text = path.read_text()
    except OSError as exc:
        raise _fail(where, f"frame.{key}: cannot read {path} ({exc.strerror or exc})") from None
    try:
        if key == "ardusub_lua":
            return frames.from_ardusub_lua(text, path.stem)
        airframe = frames.px4_airframe(text, model)
    except ValueError as exc:
        raise _fail(where, f"frame.{key} {path}: {exc}") from None
    return airframe.thrusters if model is not None else airframe


def _axes(value: Any, where: str) -> tuple[str, ...]:
    if value is None:
        return AXES_6DOF
    if not isinstance(value, list) or not value or any(a not in AXES_6DOF for a in value):
        raise _fail(where, f"axes must be a list of distinct {', '.join(AXES_6DOF)}, got {value!r}")
    if len(set(value)) != len(value):
        raise _fail(where, f"axes must be distinct, got {value!r}")
    return tuple(a for a in AXES_6DOF if a in value)


def _rigid_body(table: dict[str, Any], where: str) -> tuple[RigidBodyParameters, tuple[float, ...] | None]:
    _check_keys(table, _RIGID, where, "rigid_body.")
    missing = [key for key in _RIGID_REQUIRED if key not in table]
    if missing:
        raise _fail(where, f"rigid_body.{missing[0]} is required (required: {', '.join(_RIGID_REQUIRED)})")
    sizes = {"inertia": 3, "r_g": 3, "r_b": 3, "added_mass": 6, "linear_damping": 6,
             "quadratic_damping": 6, "reference_speed": 6}  # fmt: skip
    values: dict[str, Any] = {
        key: _vector(value, sizes[key], where, f"rigid_body.{key}")
        if key in sizes
        else _number(value, where, f"rigid_body.{key}", positive=True)
        for key, value in table.items()
    }
    speed = values.pop("reference_speed", None)
    try:
        return RigidBodyParameters(**values), speed
    except ValueError as exc:
        raise _fail(where, f"rigid_body: {exc}") from None


def loads(text: str, source: str = "<vehicle file>", base: Path | None = None) -> VehicleDescription:
    """The vehicle described by the TOML ``text`` (module docstring); ``base``: where ``[frame]`` paths
    are relative to (default the working directory).

    Raises
    ------
    VehicleFileError
        For anything the format does not allow, naming ``source``, the key and the valid choices.
    """
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise _fail(source, f"not valid TOML ({exc})") from None
    _check_keys(data, _TOP, source, "")
    if data.get("format") != FORMAT:
        raise _fail(source, f"format must be {FORMAT} (this reader's version), got {data.get('format')!r}")
    name = data.get("name")
    if not isinstance(name, str) or not _NAME.match(name):
        raise _fail(source, f"name must be lower-case letters, digits and '-', got {name!r}")
    if name in vehicles.names() or name.startswith("ardusub-"):
        raise _fail(source, f"name {name!r} is taken by a built-in vehicle ({', '.join(vehicles.names())}, "
                    "ardusub-*); choose another")  # fmt: skip
    description = data.get("description", "")
    if not isinstance(description, str):
        raise _fail(source, f"description must be a string, got {description!r}")
    axes = _axes(data.get("axes"), source)
    model = _model(_table(data, "thruster_model", source), source)
    frame_table = _table(data, "frame", source)
    rigid_table = _table(data, "rigid_body", source)
    if (frame_table is None) == ("thrusters" not in data):
        raise _fail(source, "give the thrusters either as [[thrusters]] tables or as a [frame], not both")
    built: ThrusterSet | frames.Px4Airframe | frames.ArduSubFrame
    if frame_table is not None:
        built = _frame(frame_table, model, Path.cwd() if base is None else base, source)
    else:
        if model is None:
            raise _fail(source, "[[thrusters]] need a [thruster_model] (their limits and dynamics)")
        built = _thrusters(data["thrusters"], model, source)
    rigid = None if rigid_table is None else _rigid_body(rigid_table, source)
    if rigid is not None and (not isinstance(built, ThrusterSet) or axes != AXES_6DOF):
        raise _fail(
            source, "[rigid_body] needs thruster geometry with one thruster model ([[thrusters]], or a PX4 "
            "[frame] with a [thruster_model]) and all six axes",
        )  # fmt: skip
    return _described(name, description, axes, built, rigid, source)


def _described(
    name: str,
    description: str,
    axes: tuple[str, ...],
    built: ThrusterSet | frames.Px4Airframe | frames.ArduSubFrame,
    rigid: tuple[RigidBodyParameters, tuple[float, ...] | None] | None,
    source: str,
) -> VehicleDescription:
    if isinstance(built, frames.ArduSubFrame):
        rows = [built.axes.index(a) for a in axes if a in built.axes]
        if axes != AXES_6DOF and len(rows) != len(axes):
            raise _fail(source, f"axes {list(axes)}: the ArduSub frame acts on {', '.join(built.axes)} only")
        chosen = built.axes if axes == AXES_6DOF else axes
        b = built.effectiveness[rows] if axes != AXES_6DOF else built.effectiveness
        return VehicleDescription(
            name, _frozen(b), built.bounds, chosen, None, None, source, description, built
        )
    rows = [AXES_6DOF.index(a) for a in axes]
    if isinstance(built, frames.Px4Airframe):
        thrusters, matrix, unit = built.thrusters, built.command_matrix, 1.0
    else:
        thrusters, matrix, unit = built, built.thrust_matrix, built.model.forward_max
    try:
        b, _ = normalised_effectiveness(matrix[rows], unit)
    except ValueError as exc:
        zero = [axes[int(i)] for i in re.findall(r"\d+", str(exc))]
        raise _fail(
            source, f"no thruster acts on axis {', '.join(zero)}; list the axes it can allocate, e.g. "
            f"axes = {[a for a in axes if a not in zero]}",
        ) from None  # fmt: skip
    bounds = built.bounds if isinstance(built, frames.Px4Airframe) else thrusters.bounds
    vehicle = None
    if rigid is not None:
        parameters, speed = rigid
        vehicle = Vehicle(name, 6, parameters, thrusters, thrusters.thrust_matrix, description, speed)
        b, bounds = vehicle.effectiveness, vehicle.bounds
    return VehicleDescription(name, _frozen(b), bounds, axes, thrusters, vehicle, source, description)


def _frozen(array: np.ndarray) -> np.ndarray:
    array = np.array(array, dtype=float)
    array.setflags(write=False)
    return array


def load(path: str | Path) -> VehicleDescription:
    """The vehicle in the file ``path``: a vehicle file (``.toml``), else a PX4 airframe (a text with
    ``CA_ROTOR_COUNT``) or an ArduSub script (``Motors_6DoF:add_motor`` calls), allocation only."""
    source = Path(path)
    try:
        text = source.read_text()
    except OSError as exc:
        raise _fail(str(path), f"cannot read the vehicle file ({exc.strerror or exc})") from None
    except UnicodeDecodeError:
        raise _fail(str(path), "not a text file (a vehicle file is TOML text)") from None
    if source.suffix == ".toml":
        return loads(text, str(path), source.parent)
    key = "px4" if "CA_ROTOR_COUNT" in text else "ardusub_lua" if "add_motor" in text else None
    if key is None:
        raise _fail(
            str(path), "neither a vehicle file (.toml), a PX4 airframe (CA_ROTOR_COUNT ...) nor an "
            "ArduSub script (Motors_6DoF:add_motor ...)",
        )  # fmt: skip
    name = re.sub(r"[^a-z0-9-]+", "-", source.stem.lower()).strip("-") or "vehicle"
    built = _frame({key: source.name}, None, source.parent, str(path))
    return _described(name, "", AXES_6DOF, built, None, str(path))


def resolve(name_or_path: str) -> VehicleDescription:
    """A registered vehicle (``plant.vehicles.names()``), an ArduSub frame ``ardusub-<frame>``, or a file
    (:func:`load`): the one door the command line's ``--vehicle`` goes through."""
    if name_or_path in vehicles.names():
        vehicle = vehicles.get(name_or_path)
        return VehicleDescription(
            vehicle.name, vehicle.effectiveness, vehicle.bounds, vehicle.axes, vehicle.thrusters, vehicle,
            name_or_path, vehicle.description,
        )  # fmt: skip
    frame = name_or_path.removeprefix("ardusub-")
    if name_or_path.startswith("ardusub-") and frame in frames.ARDUSUB_FRAMES:
        return _described(name_or_path, "", AXES_6DOF, frames.from_ardusub(frame), None, name_or_path)
    if not Path(name_or_path).is_file():
        known = [*vehicles.names(), *(f"ardusub-{f}" for f in frames.ARDUSUB_FRAMES)]
        raise VehicleFileError(
            f"{name_or_path}: neither a vehicle name ({', '.join(known)}) nor a file that exists"
        )
    return load(name_or_path)


# -- writing ---------------------------------------------------------------------------------------------


def _toml(value: Any) -> str:
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, tuple | list | np.ndarray):
        return "[" + ", ".join(_toml(x) for x in value) + "]"
    return repr(float(value))


def dumps(vehicle: Vehicle, name: str | None = None, description: str | None = None) -> str:
    """``vehicle`` (6 DOF, with its thrusters) as a vehicle file that :func:`loads` reads back to the same
    thrusters, model, parameters and hence the same B_bar and bounds; the thruster model is written with
    its values (``dynamics = "lag"`` or ``"none"``), not as a preset.

    Parameters
    ----------
    vehicle : Vehicle
        A 6-DOF vehicle.
    name : str, optional
        The file's ``name`` (default the vehicle's; a built-in vehicle needs another, as :func:`loads`).
    description : str, optional
        The file's ``description`` (default the vehicle's).

    Raises
    ------
    ValueError
        For a 3-DOF vehicle, or a name :func:`loads` would refuse.
    """
    if vehicle.dofs != 6:
        raise ValueError(
            f"vehicle {vehicle.name!r}: only 6-DOF vehicles have a vehicle file, not {vehicle.dofs}"
        )
    name = vehicle.name if name is None else name
    if name in vehicles.names() or not _NAME.match(name):
        raise ValueError(
            f"name {name!r}: a vehicle file needs a name of lower-case letters, digits and '-' that is "
            f"not built in ({', '.join(vehicles.names())})"
        )
    model = vehicle.thrusters.model
    text = vehicle.description if description is None else description
    lines = [
        f"format = {FORMAT}",
        f"name = {_toml(name)}",
        f"description = {_toml(text)}",
        "",
        "[thruster_model]",
        f'dynamics = "{"lag" if model.time_constant > 0.0 else "none"}"',
        f"forward_max = {_toml(model.forward_max)}",
        f"reverse_max = {_toml(model.reverse_max)}",
    ]
    if model.time_constant > 0.0:
        lines.append(f"time_constant = {_toml(model.time_constant)}")
    if math.isfinite(model.rate_limit):
        lines.append(f"rate_limit = {_toml(model.rate_limit)}")
    lines.append(f"dead_band = {_toml(model.dead_band)}")
    thrusters = vehicle.thrusters
    assert thrusters.moment_ratios is not None  # ThrusterSet fills in the default
    for i in range(thrusters.count):
        lines += ["", "[[thrusters]]"]
        if thrusters.names:
            lines.append(f"name = {_toml(thrusters.names[i])}")
        lines += [f"position = {_toml(thrusters.positions[i])}", f"axis = {_toml(thrusters.directions[i])}"]
        if thrusters.moment_ratios[i] != 0.0:
            lines.append(f"moment_ratio = {_toml(thrusters.moment_ratios[i])}")
    p = vehicle.parameters
    assert isinstance(p, RigidBodyParameters)  # dofs == 6
    lines += ["", "[rigid_body]"]
    lines += [f"{key} = {_toml(getattr(p, key))}" for key in _RIGID if key != "reference_speed"]
    lines.append(f"reference_speed = {_toml(vehicle.reference_speed)}")
    return "\n".join(lines) + "\n"
