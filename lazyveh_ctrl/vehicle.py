"""The vehicle: bicycle-model parameters, validation, TOML files and presets.

A :class:`Vehicle` holds the parameters of the chapter's linear bicycle model
(Sect. 1.1.1) and its :class:`~lazyveh_ctrl.tires.Tire` (the linear law by
default). It is frozen: derived quantities are properties and changes return
new objects (:meth:`Vehicle.replace`).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from importlib import resources

import numpy as np

from .actuator import Actuator
from .core.conventions import PARAMETER_UNITS
from .errors import LazyVehError, VehicleParameterError, plain, read_toml
from .tires import Tire

__all__ = ["DIMENSION_RANGES", "DIMENSION_UNITS", "PARAMETER_RANGES", "Vehicle"]

_OPTIONAL = ("name", "source")
#: Plausible range of each physical field, closed, in SI units: from a light
#: quadricycle or a Formula Student car to a heavy truck, so that a value
#: typed in a common wrong unit falls outside it.
#:
#: - ``mass`` 100 kg (a Formula Student car is ~200 kg) to 2e5 kg (a road
#:   train); a mass in tonnes (1.5) is refused.
#: - ``a1``, ``a2`` 0.05 m to 10 m (a bus has a wheelbase of 6 to 8 m); a
#:   length in mm or cm is refused.
#: - ``yaw_inertia`` 10 kg m^2 to 1e7 kg m^2 (a loaded heavy truck is
#:   ~1e5 to 1e6); an inertia in t m^2 (1.65) is refused.
#: - ``cornering_stiffness_front``, ``cornering_stiffness_rear``, per axle,
#:   1e4 N/rad to 1e7 N/rad: a passenger-car tire has ~3e4 to 1e5 N/rad, a
#:   truck tire ~1e5 to 3e5 N/rad, and a lumped tandem axle of eight truck
#:   tires ~2e6 N/rad; a stiffness in kN/rad (80) or N/deg is refused.
#:
#: A refused value that a unit conversion would bring into the range is named
#: in the message ("looks like kN/rad: did you mean 80000 N/rad?").
PARAMETER_RANGES = {
    "mass": (100.0, 2e5),
    "a1": (0.05, 10.0),
    "a2": (0.05, 10.0),
    "yaw_inertia": (10.0, 1e7),
    "cornering_stiffness_front": (1e4, 1e7),
    "cornering_stiffness_rear": (1e4, 1e7),
}

_STIFFNESS_SLIPS = (("kN/rad", 1e3), ("N/deg", 180.0 / math.pi))
#: The wrong units a value is likely typed in, each with its factor to SI.
_LIKELY_UNIT_SLIPS = {
    "mass": (("t", 1e3),),
    "a1": (("mm", 1e-3), ("cm", 1e-2)),
    "a2": (("mm", 1e-3), ("cm", 1e-2)),
    "yaw_inertia": (("t m^2", 1e3),),
    "cornering_stiffness_front": _STIFFNESS_SLIPS,
    "cornering_stiffness_rear": _STIFFNESS_SLIPS,
    "width": (("mm", 1e-3), ("cm", 1e-2)),
    "front_overhang": (("mm", 1e-3), ("cm", 1e-2)),
    "rear_overhang": (("mm", 1e-3), ("cm", 1e-2)),
}

#: The optional dimensions of a vehicle (``None`` when not given), with their SI
#: units: what the chapter's model does not need but a standard test does (the
#: steering-wheel angles of ISO 4138 and FMVSS 126, the footprint of ISO 3888-2).
DIMENSION_UNITS = {
    "steering_ratio": "1",
    "width": "m",
    "front_overhang": "m",
    "rear_overhang": "m",
}
#: Plausible range of each optional dimension, closed, in SI units:
#:
#: - ``steering_ratio`` (hand wheel to road wheel) 1 (a kart) to 50 (a heavy
#:   truck is ~20 to 30; a passenger car 12 to 20);
#: - ``width`` 0.5 m to 4 m (a quadricycle ~1.3 m, a truck 2.55 m); a width in
#:   mm or cm is refused;
#: - ``front_overhang``, ``rear_overhang`` (axle to bumper) 0 m to 6 m (a bus's
#:   rear overhang is ~3 m).
DIMENSION_RANGES = {
    "steering_ratio": (1.0, 50.0),
    "width": (0.5, 4.0),
    "front_overhang": (0.0, 6.0),
    "rear_overhang": (0.0, 6.0),
}


def _range_message(field: str, value: float) -> str:
    """Why ``value`` of ``field`` is outside :data:`PARAMETER_RANGES`, with the likely unit slip.

    The one wording of the range rule, used for one vehicle and for batches of
    parameter rows (:func:`lazyveh_ctrl.plant.steady_state_gains_batch`).

    Parameters
    ----------
    field : str
        A physical field of :class:`Vehicle`.
    value : float
        The value got, in the field's SI unit.

    Returns
    -------
    str
        ``"<field> must be between <low> and <high> <unit> (...), got <value>"``,
        followed by ``"; looks like <unit>: did you mean <v> <SI unit>?"`` (joined
        by "or") for every likely wrong unit that would bring the value into
        the range.

    Examples
    --------
    >>> _range_message("cornering_stiffness_front", 80.0)  # doctest: +NORMALIZE_WHITESPACE
    'cornering_stiffness_front must be between 10000 and 1e+07 N/rad (the plausible
    range of a road vehicle, per axle), got 80 N/rad; looks like kN/rad: did you mean
    80000 N/rad?'
    """
    unit = {**PARAMETER_UNITS, **DIMENSION_UNITS}[field]
    low, high = {**PARAMETER_RANGES, **DIMENSION_RANGES}[field]
    per_axle = ", per axle" if field.startswith("cornering_stiffness") else ""
    shown = "" if unit == "1" else f" {unit}"  # a ratio has no unit to print
    text = (f"{field} must be between {low:g} and {high:g}{shown} (the plausible range of "
            f"a road vehicle{per_axle}), got {value:g}{shown}")
    hints = [f"looks like {slip}: did you mean {value * factor:.6g} {unit}?"
             for slip, factor in _LIKELY_UNIT_SLIPS.get(field, ())
             if low <= value * factor <= high]
    return f"{text}; {' or '.join(hints)}" if hints else text


def _check_field(field: str, value) -> float:
    """One physical field or dimension as a float, or :class:`VehicleParameterError`."""
    unit = {**PARAMETER_UNITS, **DIMENSION_UNITS}[field]
    low, high = {**PARAMETER_RANGES, **DIMENSION_RANGES}[field]
    shown = "" if unit == "1" else f" {unit}"
    if isinstance(value, bool) or not isinstance(value, int | float | np.floating
                                                 | np.integer):
        raise VehicleParameterError(
            f"{field} must be a number{' in' + shown if shown else ''}, got {value!r} of type "
            f"{type(value).__name__}")
    try:
        number = float(value)
    except OverflowError:  # an int beyond the float range
        raise VehicleParameterError(
            f"{field} must be between {low:g} and {high:g}{shown}, got an integer of "
            f"{len(str(abs(value)))} digits") from None
    if not (math.isfinite(number) and (number > 0 or number == low == 0)):
        sign = ">= 0" if low == 0 else "> 0"
        raise VehicleParameterError(f"{field} must be finite and {sign}{shown}, got "
                                    f"{plain(value)}")
    if not (low <= number <= high):
        raise VehicleParameterError(_range_message(field, number))
    return number


_TIRE_KEYS = tuple(f.name for f in dataclasses.fields(Tire))


def _as_tire(value) -> Tire:
    """A :class:`Tire`, from itself or from a mapping of its fields (a ``[tire]`` table)."""
    if isinstance(value, Tire):
        return value
    if not isinstance(value, dict):
        raise VehicleParameterError(
            f"tire must be a Tire or a table of its fields, got {value!r} of type "
            f"{type(value).__name__}")
    unknown = set(value) - set(_TIRE_KEYS)
    if unknown:
        raise VehicleParameterError(
            f"unknown tire key(s) {sorted(unknown)}; allowed: {', '.join(_TIRE_KEYS)}")
    return Tire(**value)


@dataclasses.dataclass(frozen=True)
class Vehicle:
    """Parameters of the linear bicycle model.

    Parameters
    ----------
    mass : float
        Mass m [kg].
    a1 : float
        Distance from the mass centre to the front axle [m].
    a2 : float
        Distance from the mass centre to the rear axle [m].
    yaw_inertia : float
        Yaw moment of inertia I_z [kg m^2].
    cornering_stiffness_front, cornering_stiffness_rear : float
        Cornering stiffness C_alpha1, C_alpha2 of the whole axle [N/rad].
    name : str, optional
        Label used in plots and reports.
    source : str, optional
        Where the numbers come from.
    tire : Tire or mapping, optional
        The tire law of the axles (:class:`~lazyveh_ctrl.tires.Tire`, or the
        keyword arguments of one); default the chapter's linear law,
        ``Tire()``. The cornering stiffnesses above are its slopes at zero
        slip, whichever the law.
    actuator : Actuator or mapping, optional
        The steering system between the commanded and the road-wheel steer
        (:class:`~lazyveh_ctrl.actuator.Actuator`: delay, lag, limits, or the
        keyword arguments of one); default the ideal ``Actuator()``. It acts
        where a law commands the steer, in :func:`~lazyveh_ctrl.follow_road`
        (and :mod:`lazyveh_ctrl.margins`); a maneuver's steer
        (:func:`~lazyveh_ctrl.simulate`) is the road-wheel steer itself.
    steering_ratio : float, optional
        Hand-wheel to road-wheel steering ratio [-]: the standard tests'
        steering-wheel angles (:mod:`lazyveh_ctrl.proving_ground`).
    width : float, optional
        Overall width [m] (ISO 3888-2's gate widths and footprint).
    front_overhang, rear_overhang : float, optional
        Front axle to front bumper, rear axle to rear bumper [m] (the
        footprint's corners). None of the four enters the chapter's model;
        each is ``None`` unless given, and a test that needs one says so
        (:meth:`require`).

    Raises
    ------
    VehicleParameterError
        If a physical field is not a number (bools and strings are refused),
        not finite and > 0, or outside its plausible range
        :data:`PARAMETER_RANGES`, or ``name`` or ``source`` is not a string,
        or an optional dimension is given and not a number in its range
        :data:`DIMENSION_RANGES`,
        or ``tire`` is not a Tire (or its keywords), or a stated Pacejka
        ``B`` does not give the cornering stiffness
        (:meth:`~lazyveh_ctrl.tires.Tire.check_vehicle`).
    ActuatorError
        ``actuator`` not an Actuator (or its keywords), or a bad field of it
        (:class:`~lazyveh_ctrl.actuator.Actuator`).

    Examples
    --------
    >>> car = Vehicle.from_preset("chapter")
    >>> car.wheelbase
    2.5
    >>> round(car.stability_factor, 8)
    0.00133333
    >>> car.tire.model
    'linear'
    >>> from lazyveh_ctrl.tires import Tire
    >>> car.replace(tire=Tire("fiala", mu=0.9)).tire.mu
    0.9
    """

    mass: float
    a1: float
    a2: float
    yaw_inertia: float
    cornering_stiffness_front: float
    cornering_stiffness_rear: float
    name: str = ""
    source: str = ""
    tire: Tire = Tire()
    actuator: Actuator = Actuator()
    steering_ratio: float | None = None
    width: float | None = None
    front_overhang: float | None = None
    rear_overhang: float | None = None

    def __post_init__(self):
        for field in PARAMETER_UNITS:
            object.__setattr__(self, field, _check_field(field, getattr(self, field)))
        for field in DIMENSION_UNITS:
            if getattr(self, field) is not None:
                object.__setattr__(self, field, _check_field(field, getattr(self, field)))
        for field in _OPTIONAL:
            if not isinstance(getattr(self, field), str):
                raise VehicleParameterError(
                    f"{field} must be a string, got {getattr(self, field)!r}")
        object.__setattr__(self, "tire", _as_tire(self.tire))
        object.__setattr__(self, "actuator", Actuator.from_dict(self.actuator, "actuator"))
        self.tire.check_vehicle(self.params)

    # -- derived quantities ------------------------------------------------
    @property
    def wheelbase(self) -> float:
        """Wheelbase l = a1 + a2 [m]."""
        return self.a1 + self.a2

    @property
    def stability_factor(self) -> float:
        r"""Stability factor K [s^2/m^2], eq. (1.31).

        .. math:: K = \frac{m}{l^2}\left(\frac{a_2}{C_{\alpha 1}}
                  - \frac{a_1}{C_{\alpha 2}}\right)

        This is the hand-written formula; :mod:`lazyveh_ctrl.symbolic`
        derives the same from the denominator of the steady-state responses.
        """
        return (self.mass / self.wheelbase**2
                * (self.a2 / self.cornering_stiffness_front
                   - self.a1 / self.cornering_stiffness_rear))

    def require(self, field: str, test: str) -> float:
        """The optional dimension ``field`` (a key of :data:`DIMENSION_UNITS`) that ``test`` needs.

        Raises
        ------
        VehicleParameterError
            The vehicle has no such value: the one-line message names the
            test, the field, its unit and the TOML key that gives it.

        Examples
        --------
        >>> Vehicle.from_preset("chapter").require("width", "iso3888-2")
        Traceback (most recent call last):
        ...
        lazyveh_ctrl.errors.VehicleParameterError: iso3888-2 needs the vehicle's width [m]: \
the vehicle 'chapter' has none; give it as width = ... in the [vehicle] table of its TOML \
file (or Vehicle.replace(width=...))
        """
        value = getattr(self, field)
        if value is None:
            raise VehicleParameterError(
                f"{test} needs the vehicle's {field} [{DIMENSION_UNITS[field]}]: the vehicle "
                f"{self.name or 'given'!r} has none; give it as {field} = ... in the [vehicle] "
                f"table of its TOML file (or Vehicle.replace({field}=...))")
        return value

    @property
    def params(self) -> np.ndarray:
        """The physical fields as an array in :data:`PARAMETER_UNITS` order."""
        return np.array([getattr(self, f) for f in PARAMETER_UNITS])

    def replace(self, **changes) -> Vehicle:
        """Return a copy with some fields changed (validated again)."""
        unknown = (set(changes) - set(PARAMETER_UNITS) - set(_OPTIONAL) - set(DIMENSION_UNITS)
                   - {"tire", "actuator"})
        if unknown:
            raise TypeError(f"unknown Vehicle field(s): {', '.join(sorted(unknown))}")
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict:
        """The fields as a plain dict (SI units); ``tire``, ``actuator`` as dicts of their fields.

        ``Vehicle(**car.to_dict())`` is ``car`` again.
        """
        return dataclasses.asdict(self)

    # -- files and presets ---------------------------------------------------
    @classmethod
    def from_toml(cls, path) -> Vehicle:
        """Read a vehicle from a TOML file with a ``[vehicle]`` table.

        The table holds exactly the physical fields of :class:`Vehicle` (SI
        units) and, optionally, ``name``, ``source`` and the dimensions
        ``steering_ratio`` [-], ``width``, ``front_overhang``,
        ``rear_overhang`` [m] (:data:`DIMENSION_RANGES`). An optional
        ``[tire]`` table holds the fields of :class:`~lazyveh_ctrl.tires.Tire`
        (``model``, ``mu``, ``cg_height``, ``B_front``, ``C_front``,
        ``E_front``, ``B_rear``, ``C_rear``, ``E_rear``); without it the tire
        law is the linear one. An optional ``[actuator]`` table holds the
        fields of :class:`~lazyveh_ctrl.actuator.Actuator` (``T_d`` [s],
        ``tau_s`` [s], ``delta_max`` [rad], ``delta_rate_max`` [rad/s]);
        without it the actuator is ideal.

        Raises
        ------
        VehicleParameterError
            On an unreadable file, a missing or unknown key, a wrong type or a
            non-finite value, in any table; the message names the key, the
            table and the file.
        """
        return cls._from_toml_data(read_toml(path, "vehicle file", VehicleParameterError),
                                   str(path))

    @classmethod
    def _from_toml_data(cls, data: dict, where: str) -> Vehicle:
        table = data.get("vehicle")
        if not isinstance(table, dict):
            raise VehicleParameterError(f"{where}: no [vehicle] table")
        extra = set(data) - {"vehicle", "tire", "actuator"}
        if extra:
            raise VehicleParameterError(
                f"{where}: unknown top-level key(s) {sorted(extra)}; only [vehicle] and [tire] "
                "tables and an [actuator] table are allowed")
        unknown = set(table) - set(PARAMETER_UNITS) - set(_OPTIONAL) - set(DIMENSION_UNITS)
        if unknown:
            raise VehicleParameterError(
                f"{where}: unknown key(s) {sorted(unknown)} in [vehicle]; allowed: "
                f"{', '.join(list(PARAMETER_UNITS) + list(_OPTIONAL) + list(DIMENSION_UNITS))}")
        missing = [k for k in PARAMETER_UNITS if k not in table]
        if missing:
            raise VehicleParameterError(f"{where}: missing key(s) {missing} in [vehicle]")
        tire = Tire()
        if "tire" in data:
            try:
                tire = _as_tire(data["tire"])
            except LazyVehError as exc:  # the same checks, with the file named
                raise VehicleParameterError(f"{where}: [tire] {exc}") from None
        actuator = Actuator()
        if "actuator" in data:
            try:
                actuator = Actuator.from_dict(data["actuator"])
            except LazyVehError as exc:  # the same checks, with the file named
                raise VehicleParameterError(f"{where}: [actuator] {exc}") from None
        try:
            return cls(**table, tire=tire, actuator=actuator)
        except VehicleParameterError as exc:  # the same checks, with the file named
            raise VehicleParameterError(f"{where}: [vehicle] {exc}") from None

    @staticmethod
    def presets() -> list[str]:
        """Names of the vehicle presets shipped with the package."""
        return list(_preset_names())

    @classmethod
    def from_preset(cls, name: str) -> Vehicle:
        """Load a shipped preset by name (see :meth:`presets`).

        The shipped files are read once per process (a Vehicle is immutable).

        Raises
        ------
        VehicleParameterError
            If there is no preset of that name.
        """
        names = _preset_names()
        if not isinstance(name, str) or name not in names:
            raise VehicleParameterError(
                f"unknown vehicle preset {name!r}; available: {', '.join(names)}")
        return _preset(cls, name)


@functools.cache
def _preset_names() -> tuple[str, ...]:
    folder = resources.files("lazyveh_ctrl") / "presets" / "vehicles"
    return tuple(sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml")))


@functools.cache
def _preset(cls, name: str) -> Vehicle:
    res = resources.files("lazyveh_ctrl") / "presets" / "vehicles" / f"{name}.toml"
    return cls._from_toml_data(read_toml(res, "vehicle preset", VehicleParameterError),
                               f"preset {name!r}")
