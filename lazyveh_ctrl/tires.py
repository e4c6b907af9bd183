r"""Lateral tire laws beyond the linear one, axle loads and the :class:`Tire` table.

The chapter keeps :math:`a_y` at or under 0.5 g because its tire law (1.3) is
linear. Here each axle may instead follow

``"linear"``
    :math:`F_y = -C_\alpha\alpha`, eq. (1.3): the default everywhere;
``"fiala"``
    the brush model: a cubic in :math:`\tan\alpha` below the sliding angle
    :math:`\alpha_{sl} = \arctan(3\mu F_z/C_\alpha)`, and :math:`-\mu F_z\,
    \mathrm{sign}\,\alpha` beyond;
``"pacejka"``
    the Magic Formula :math:`-D\sin(C\arctan(B\alpha - E(B\alpha -
    \arctan B\alpha)))` with :math:`D = \mu F_z` and :math:`BCD = C_\alpha`.

All three have the slope :math:`-C_\alpha` at zero slip, so at small slip
they are the chapter's model. The force laws themselves are generated from
the sympy derivation (:func:`lazyveh_ctrl.symbolic.derive_tires`) into
:mod:`lazyveh_ctrl.core.derived`; this module adds the loads, the peak, the
inverse (the slip that gives a force) and the validated :class:`Tire`.

Loads and stiffness
-------------------
The static axle loads are :math:`F_{z1} = m g a_2/l`, :math:`F_{z2} = m g
a_1/l`. With a CG height :math:`h` and a longitudinal acceleration
:math:`a_x` they become :math:`F_{z1} = m(g a_2 - a_x h)/l`, :math:`F_{z2} =
m(g a_1 + a_x h)/l`. The cornering stiffness of an axle is taken
proportional to its load (a constant cornering-stiffness coefficient
:math:`C_\alpha/F_z`, as in CommonRoad's :math:`K_y = p_{Ky1} F_z`): the
vehicle's ``cornering_stiffness_*`` hold at the static load, the Fiala
sliding angle and the Pacejka :math:`B, C, E` do not depend on the load, and
at :math:`a_x = 0` everything is the static model. An axle whose load falls
to zero or below has lifted off: it carries no force.
"""

from __future__ import annotations

import dataclasses
import math
import operator
import types

import numpy as np

from .core import derived
from .core.model import GRAVITY
from .errors import OperatingPointError, VehicleParameterError, check_option, plain

__all__ = [
    "PACEJKA_SHAPE_RTOL",
    "TIRE_MODELS",
    "TIRE_RANGES",
    "Tire",
    "axle_forces",
    "axle_law",
    "axle_loads",
    "axle_peak_forces",
    "axle_peak_slips",
    "axle_slips_for_forces",
    "axle_slopes",
    "axle_stiffness",
    "check_longitudinal_acceleration",
    "float_lateral_force",
    "lateral_force",
    "lateral_force_slope",
    "pacejka_stiffness_factor",
    "peak_force",
    "peak_slip",
    "slip_for_force",
]

#: The tire laws, the values of :attr:`Tire.model`.
TIRE_MODELS = ("linear", "fiala", "pacejka")

#: Plausible range of each number of a :class:`Tire` in SI units, with whether
#: each bound is included: friction from ice to a racing slick, CG heights of
#: a model car to a truck, and the Magic Formula shapes for which the curve
#: rises to its peak :math:`D = \mu F_z` (:math:`1 < C < 2`) and its argument
#: grows with the slip (:math:`E < 1`).
TIRE_RANGES = {
    "mu": (0.01, 3.0, "[]"),
    "cg_height": (0.01, 10.0, "[]"),
    "B": (1e-3, 1e4, "[]"),
    "C": (1.0, 2.0, "()"),
    "E": (-10.0, 1.0, "[)"),
}
_UNITS = {"mu": "", "cg_height": "m", "B": "1/rad", "C": "", "E": ""}  # "": [-]
_SHAPES = ("B_front", "C_front", "E_front", "B_rear", "C_rear", "E_rear")
#: Relative tolerance within which a stated Pacejka ``B`` must give the axle's
#: cornering stiffness, :math:`|BCD/C_\alpha - 1| \le` this.
PACEJKA_SHAPE_RTOL = 1e-6


def _check_number(name: str, value, kind: str) -> float:
    """One number of a tire as a float in its range, or :class:`VehicleParameterError`."""
    low, high, closed = TIRE_RANGES[kind]
    label = f"tire {name} [{_UNITS[kind] or '-'}]"
    if isinstance(value, bool) or not isinstance(value, int | float | np.floating | np.integer):
        raise VehicleParameterError(
            f"{label} must be a number, got {value!r} of type {type(value).__name__}")
    number = float(value)
    if not math.isfinite(number):
        raise VehicleParameterError(f"{label} must be finite, got {plain(value)}")
    if kind in ("mu", "cg_height", "B") and number <= 0:
        raise VehicleParameterError(f"{label} must be > 0, got {number!r}")
    above = number >= low if closed[0] == "[" else number > low
    below = number <= high if closed[1] == "]" else number < high
    if not (above and below):
        why = {"C": " (the Magic Formula reaches its peak D = mu F_z only for 1 < C < 2)",
               "E": " (for E < 1 the Magic Formula's argument grows with the slip)"}
        raise VehicleParameterError(
            f"{label} must be {_range_text(kind)}{why.get(kind, '')}, got {number!r}")
    return number


@dataclasses.dataclass(frozen=True)
class Tire:
    r"""The tire law of a vehicle's axles, with friction, CG height and shape.

    Parameters
    ----------
    model : {'linear', 'fiala', 'pacejka'}
        The lateral force law of both axles (see the module docstring).
    mu : float, optional
        Friction coefficient :math:`\mu` [-], between 0.01 and 3. Required by
        ``'fiala'`` and ``'pacejka'``; the linear law has no friction limit
        and refuses it.
    cg_height : float, optional
        Height :math:`h` of the mass centre [m], between 0.01 and 10: with
        it, a longitudinal acceleration :math:`a_x` moves load between the
        axles. Without it the loads are static.
    B_front, B_rear : float, optional
        Magic Formula stiffness factor :math:`B` [1/rad] (``'pacejka'`` only).
        It is fixed by the axle's cornering stiffness, :math:`B =
        C_\alpha/(C\mu F_z)`: leave it out to have it so, or state it as a
        check (the :class:`~lazyveh_ctrl.Vehicle` refuses a B that misses by
        more than :data:`PACEJKA_SHAPE_RTOL`).
    C_front, C_rear : float, optional
        Magic Formula shape factor :math:`C` [-], 1 < C < 2; required by
        ``'pacejka'``.
    E_front, E_rear : float, optional
        Magic Formula curvature factor :math:`E` [-], -10 <= E < 1; required
        by ``'pacejka'``.

    Raises
    ------
    OptionError
        An unknown ``model``.
    VehicleParameterError
        A number that is not a finite number within :data:`TIRE_RANGES`
        (``mu <= 0`` included), a missing ``mu`` or Pacejka shape, or a value
        the model does not use (``mu`` of the linear law, Pacejka shapes of
        another law).

    Examples
    --------
    >>> Tire()
    Tire(model='linear', mu=None, cg_height=None, ...)
    >>> Tire("fiala", mu=0.9).model
    'fiala'
    >>> Tire("fiala", mu=0.0)
    Traceback (most recent call last):
    ...
    lazyveh_ctrl.errors.VehicleParameterError: tire mu [-] must be > 0, got 0.0
    """

    model: str = "linear"
    mu: float | None = None
    cg_height: float | None = None
    B_front: float | None = None
    C_front: float | None = None
    E_front: float | None = None
    B_rear: float | None = None
    C_rear: float | None = None
    E_rear: float | None = None

    def __post_init__(self):
        check_option("tire model", self.model, TIRE_MODELS)
        if self.model == "linear":
            if self.mu is not None:
                raise VehicleParameterError(
                    f"tire mu [-] is not used by the linear tire law (it has no friction "
                    f"limit), got mu = {self.mu!r}; choose model 'fiala' or 'pacejka', or "
                    "leave mu out")
        elif self.mu is None:
            raise VehicleParameterError(
                f"tire mu [-] (the friction coefficient, {_range_text('mu')}) is required by "
                f"the {self.model} tire law")
        else:
            object.__setattr__(self, "mu", _check_number("mu", self.mu, "mu"))
        if self.cg_height is not None:
            object.__setattr__(self, "cg_height",
                               _check_number("cg_height", self.cg_height, "cg_height"))
        for name in _SHAPES:
            value = getattr(self, name)
            if self.model != "pacejka":
                if value is not None:
                    raise VehicleParameterError(
                        f"tire {name} is a Pacejka (Magic Formula) factor; the {self.model} "
                        f"tire law does not use it, got {name} = {value!r}")
                continue
            if value is None:
                if name[0] != "B":
                    word = "shape" if name[0] == "C" else "curvature"
                    raise VehicleParameterError(
                        f"tire {name} [-] (the Magic Formula {word} factor, "
                        f"{_range_text(name[0])}) is required by the pacejka tire law")
                continue
            object.__setattr__(self, name, _check_number(name, value, name[0]))

    def with_law(self, model: str | None = None, mu: float | None = None) -> Tire:
        """The same tire under another law or friction coefficient.

        What the new law does not use is dropped (``mu`` for the linear law,
        the Magic Formula factors for any law but ``'pacejka'``); what it uses
        is kept from this tire unless given (``cg_height``, ``mu``, the
        shapes), except the Pacejka ``B``, which a new ``mu`` changes: it is
        derived again from the cornering stiffness.

        Parameters
        ----------
        model : {'linear', 'fiala', 'pacejka'}, optional
            The law; default this tire's.
        mu : float, optional
            Friction coefficient [-]; default this tire's.

        Returns
        -------
        Tire
            Validated as any :class:`Tire`: a ``mu`` given to the linear law,
            or ``'pacejka'`` from a tire without shapes, is refused.

        Examples
        --------
        >>> Tire("fiala", mu=0.9, cg_height=0.5).with_law(mu=0.5)
        Tire(model='fiala', mu=0.5, cg_height=0.5, ...)
        >>> Tire("fiala", mu=0.9).with_law("linear").mu is None
        True
        """
        fields = dataclasses.asdict(self)
        fields["model"] = self.model if model is None else model
        if mu is not None:
            fields["mu"] = mu
        elif fields["model"] == "linear":
            fields["mu"] = None
        if fields["model"] != "pacejka":
            fields.update(dict.fromkeys(_SHAPES))
        elif mu is not None:
            fields.update(B_front=None, B_rear=None)
        return Tire(**fields)

    @property
    def load_transfer(self) -> bool:
        """Whether a longitudinal acceleration moves load between the axles (a CG height)."""
        return self.cg_height is not None

    @property
    def shape_c(self) -> tuple[float, float] | None:
        """Magic Formula ``(C_front, C_rear)``, or None for another law."""
        return None if self.model != "pacejka" else (self.C_front, self.C_rear)

    @property
    def shape_e(self) -> tuple[float, float] | None:
        """Magic Formula ``(E_front, E_rear)``, or None for another law."""
        return None if self.model != "pacejka" else (self.E_front, self.E_rear)

    def law_params(self) -> dict:
        """The numbers the axle functions take, as keyword arguments.

        Returns
        -------
        dict
            ``mu``, ``shape_c``, ``shape_e``, ``cg_height`` (None where the
            law does not use them), for :func:`axle_forces` and its siblings.
        """
        return {"mu": self.mu, "shape_c": self.shape_c, "shape_e": self.shape_e,
                "cg_height": self.cg_height}

    def check_vehicle(self, params) -> None:
        r"""Check the stated Pacejka B against a vehicle's cornering stiffness.

        Parameters
        ----------
        params : array_like, shape (6,)
            Vehicle parameters (:data:`lazyveh_ctrl.core.conventions.PARAM_NAMES`).

        Raises
        ------
        VehicleParameterError
            If a stated ``B_front`` or ``B_rear`` does not give the axle's
            cornering stiffness (:math:`BCD = C_\alpha`, :math:`D = \mu F_z`
            at the static load) within :data:`PACEJKA_SHAPE_RTOL`; the message
            gives the B that does.
        """
        if self.model != "pacejka":
            return
        p = np.asarray(params, dtype=float)
        loads = axle_loads(p)
        for i, axle in enumerate(("front", "rear")):
            stated = getattr(self, f"B_{axle}")
            if stated is None:
                continue
            c_alpha, shape = float(p[4 + i]), getattr(self, f"C_{axle}")
            wanted = float(pacejka_stiffness_factor(c_alpha, loads[i], self.mu, shape))
            if abs(stated / wanted - 1) > PACEJKA_SHAPE_RTOL:
                raise VehicleParameterError(
                    f"tire B_{axle} = {stated!r} 1/rad does not give the {axle} cornering "
                    f"stiffness: B C D = C_alpha{i + 1} with D = mu F_z{i + 1} needs B_{axle} = "
                    f"{wanted:.10g} 1/rad (C_alpha{i + 1} = {c_alpha:g} N/rad, C_{axle} = "
                    f"{shape:g}, mu = {self.mu:g}, static F_z{i + 1} = {loads[i]:.6g} N), within "
                    f"a relative {PACEJKA_SHAPE_RTOL:g}; leave B_{axle} out to have it so")


def _range_text(kind: str) -> str:
    """``">= 0.01 and <= 3"``: the range of a tire number, in words."""
    low, high, closed = TIRE_RANGES[kind]
    low_op = ">=" if closed[0] == "[" else ">"
    high_op = "<=" if closed[1] == "]" else "<"
    return f"{low_op} {low:g} and {high_op} {high:g}"


# -- one axle ------------------------------------------------------------------------------

def pacejka_stiffness_factor(cornering_stiffness, F_z, mu, C):
    r"""The Magic Formula's :math:`B = C_\alpha/(C\mu F_z)` [1/rad]: :math:`BCD = C_\alpha`.

    Parameters
    ----------
    cornering_stiffness : array_like
        :math:`C_\alpha` at the load ``F_z`` [N/rad].
    F_z : array_like
        Load [N], > 0.
    mu : array_like
        Friction coefficient [-].
    C : array_like
        Shape factor [-].

    Returns
    -------
    ndarray
        B [1/rad]; it does not depend on the load when :math:`C_\alpha`
        is proportional to it.
    """
    return np.asarray(cornering_stiffness, dtype=float) / (np.asarray(C, dtype=float)
                                                           * np.asarray(mu, dtype=float)
                                                           * np.asarray(F_z, dtype=float))


def lateral_force(model: str, alpha, F_z, mu, cornering_stiffness, C=None, E=None):
    r"""Lateral force of one axle [N], with the chapter's sign (eq. 1.3).

    Parameters
    ----------
    model : {'linear', 'fiala', 'pacejka'}
        The law.
    alpha : array_like
        Tire side-slip angle [rad], eq. (1.2).
    F_z : array_like
        Load of the axle [N]; where it is <= 0 the axle has lifted off and
        the force is 0.
    mu : array_like or None
        Friction coefficient [-] (``'fiala'``, ``'pacejka'``).
    cornering_stiffness : array_like
        :math:`C_\alpha` at the load ``F_z`` [N/rad].
    C, E : array_like, optional
        Magic Formula shape and curvature factors (``'pacejka'``).

    Returns
    -------
    ndarray
        :math:`F_y`, broadcast over the arguments; the slope at zero slip is
        :math:`-C_\alpha`.

    Examples
    --------
    >>> float(lateral_force("fiala", 0.5, 5000.0, 0.9, 60000.0))  # sliding: -mu F_z
    -4500.0
    """
    return _law("force", model, alpha, F_z, mu, cornering_stiffness, C, E)


def lateral_force_slope(model: str, alpha, F_z, mu, cornering_stiffness, C=None, E=None):
    r"""Slope :math:`\partial F_y/\partial\alpha` of one axle [N/rad].

    Parameters are those of :func:`lateral_force`. It is
    :math:`-C_\alpha` at zero slip, 0 where a Fiala tire slides and
    positive beyond a Pacejka peak.
    """
    return _law("slope", model, alpha, F_z, mu, cornering_stiffness, C, E)


def _law(what, model, alpha, F_z, mu, c_alpha, shape_c, shape_e):
    check_option("tire model", model, TIRE_MODELS)
    alpha = np.asarray(alpha, dtype=float)
    c_alpha = np.asarray(c_alpha, dtype=float)
    if model == "linear":
        if what == "force":
            return derived.tire_force_linear(alpha, c_alpha)
        return np.broadcast_to(derived.tire_slope_linear(c_alpha),
                               np.broadcast_shapes(alpha.shape, c_alpha.shape)).copy()
    f_z = np.asarray(F_z, dtype=float)
    lifted = ~(f_z > 0)
    f_safe = np.where(lifted, 1.0, f_z)
    c_safe = np.where(lifted, 1.0, c_alpha)
    fun = getattr(derived, f"tire_{what}_{model}")
    if model == "fiala":
        out = fun(alpha, f_safe, mu, c_safe)
    else:
        out = fun(alpha, f_safe, mu, c_safe, shape_c, shape_e)
    return np.where(lifted, 0.0, out) if np.any(lifted) else out


def _float_sign(x):
    return float((x > 0) - (x < 0))


#: The numpy functions of :mod:`lazyveh_ctrl.core.derived`'s tire laws, on Python floats.
_FLOAT_NUMPY = types.SimpleNamespace(
    tan=math.tan, arctan=math.atan, sin=math.sin, sign=_float_sign, less=operator.lt,
    where=lambda cond, a, b: a if cond else b, asarray=lambda x, dtype=None: x)
_FLOAT_LAWS: dict = {}


def float_lateral_force(model: str):
    r"""The force law of :func:`lateral_force` on Python floats, for a fixed-step kernel.

    The same generated expression (the code object of
    :mod:`lazyveh_ctrl.core.derived`'s ``tire_force_<model>``) run with
    :mod:`math` in place of numpy: one law, about ten times cheaper per
    call on a single slip than the array version. A load ``F_z <= 0`` gives
    0, as in :func:`lateral_force`.

    Parameters
    ----------
    model : {'linear', 'fiala', 'pacejka'}
        The law.

    Returns
    -------
    callable
        ``force(alpha, F_z, mu, cornering_stiffness, C, E) -> float`` [N]
        (``mu``, ``C``, ``E`` are ignored where the law has none).

    Examples
    --------
    >>> force = float_lateral_force("fiala")
    >>> force(0.5, 5000.0, 0.9, 60000.0, None, None)  # sliding: -mu F_z
    -4500.0
    """
    check_option("tire model", model, TIRE_MODELS)
    law = _FLOAT_LAWS.get(model)
    if law is None:
        fun = getattr(derived, f"tire_force_{model}")
        code = types.FunctionType(fun.__code__, dict(fun.__globals__, numpy=_FLOAT_NUMPY))
        if model == "linear":
            def law(alpha, f_z, mu, c_alpha, shape_c, shape_e):
                return code(alpha, c_alpha)
        elif model == "fiala":
            def law(alpha, f_z, mu, c_alpha, shape_c, shape_e):
                return code(alpha, f_z, mu, c_alpha) if f_z > 0 else 0.0
        else:
            def law(alpha, f_z, mu, c_alpha, shape_c, shape_e):
                return code(alpha, f_z, mu, c_alpha, shape_c, shape_e) if f_z > 0 else 0.0
        _FLOAT_LAWS[model] = law
    return law


def axle_law(model: str, F_z, mu, cornering_stiffness, C=None, E=None, *,
             floats: bool = False):
    r"""The force law of axles whose loads are fixed: ``alpha -> F_y``, for a kernel's stages.

    :func:`lateral_force` with everything that does not depend on the slip
    computed once (a kernel calls the law at every stage with the same loads):

    * Fiala: :math:`F_y = -\mu F_z\,u\,((|u| - 3)|u| + 3)` with :math:`u =
      C_\alpha\tan\alpha/(3\mu F_z)`, the slip clipped to
      :math:`\pm\alpha_{sl}`: the cubic reaches :math:`-\mu F_z\,\mathrm{sign}
      \,\alpha` there (:math:`|u| = 1`) with zero slope, so the clip is the
      sliding branch;
    * Pacejka: :math:`F_y = D\sin(C\arctan(E(B\alpha - \arctan B\alpha) -
      B\alpha))` with :math:`D = \mu F_z`, :math:`B = C_\alpha/(C D)`;
    * linear: :math:`-C_\alpha\alpha`.

    The same law as the generated expressions of
    :mod:`lazyveh_ctrl.core.derived` in another order of operations: within a
    few ulp of :func:`lateral_force` (``tests/test_tires.py``). A load
    ``F_z <= 0`` (a lifted axle) gives 0.

    Parameters
    ----------
    model : {'linear', 'fiala', 'pacejka'}
        The law.
    F_z, mu, cornering_stiffness, C, E : array_like or float
        As :func:`lateral_force`, one value per axle (any shape; ``alpha``
        must broadcast to it).
    floats : bool
        Return a law on one Python float (the arguments scalars), with
        :mod:`math`: for a scheme that steps one trajectory on floats.

    Returns
    -------
    callable
        ``force(alpha) -> F_y`` [N]: an array of the arguments' shape, or a
        float.

    Examples
    --------
    >>> force = axle_law("fiala", 5000.0, 0.9, 60000.0, floats=True)
    >>> force(0.5)  # sliding: -mu F_z
    -4500.0
    >>> bool(abs(force(0.01) - float(lateral_force("fiala", 0.01, 5000.0, 0.9, 6e4))) < 1e-9)
    True
    """
    check_option("tire model", model, TIRE_MODELS)
    if floats:
        return _float_axle_law(model, float(F_z), mu, float(cornering_stiffness), C, E)
    c_alpha = np.asarray(cornering_stiffness, dtype=float)
    if model == "linear":
        minus_c = -c_alpha

        def linear(alpha):
            return minus_c * alpha

        return linear
    f_z = np.asarray(F_z, dtype=float)
    on = f_z > 0
    safe = np.where(on, f_z, 1.0)
    peak = np.asarray(mu, dtype=float) * safe
    if model == "fiala":
        slide = np.where(on, np.arctan(3 * peak / c_alpha), np.inf)
        k = np.where(on, c_alpha / (3 * peak), 0.0)
        minus_peak = np.where(on, -peak, 0.0)
        low = -slide

        def fiala(alpha):
            u = np.asarray(np.maximum(alpha, low))  # an array, also of one slip
            np.minimum(u, slide, out=u)  # nan stays nan
            np.tan(u, out=u)
            u *= k
            w = np.abs(u)
            w -= 3.0
            w *= np.abs(u)
            w += 3.0
            w *= u
            w *= minus_peak
            return w

        return fiala
    shape = np.asarray(C, dtype=float)
    curv = np.asarray(E, dtype=float)
    b = np.where(on, c_alpha / (shape * peak), 0.0)
    d = np.where(on, peak, 0.0)

    def pacejka(alpha):
        u = b * alpha
        w = np.asarray(np.arctan(u))  # an array, also of one slip
        np.subtract(u, w, out=w)
        w *= curv
        w -= u
        np.arctan(w, out=w)
        w *= shape
        np.sin(w, out=w)
        w *= d
        return w

    return pacejka


def _float_axle_law(model, f_z, mu, c_alpha, shape_c, shape_e):
    """:func:`axle_law` on one Python float (``floats=True``)."""
    if model == "linear" or not f_z > 0:
        minus_c = -c_alpha if model == "linear" else 0.0
        return lambda alpha: minus_c * alpha
    peak = float(mu) * f_z
    tan, atan = math.tan, math.atan
    if model == "fiala":
        slide = math.atan(3 * peak / c_alpha)
        k = c_alpha / (3 * peak)

        def fiala(alpha):
            if alpha > slide:
                alpha = slide
            elif alpha < -slide:  # nan stays nan
                alpha = -slide
            u = tan(alpha) * k
            au = abs(u)
            return -peak * (((au - 3.0) * au + 3.0) * u)

        return fiala
    shape, curv = float(shape_c), float(shape_e)
    b = c_alpha / (shape * peak)
    sin = math.sin

    def pacejka(alpha):
        u = b * alpha
        return peak * sin(shape * atan(curv * (u - atan(u)) - u))

    return pacejka


def peak_force(model: str, F_z, mu):
    r"""Largest force magnitude of one axle [N]: :math:`\mu F_z`, or inf for the linear law.

    For the Fiala tire it is the sliding force; for the Magic Formula the
    peak :math:`D` (reached because :math:`1 < C < 2`).
    """
    check_option("tire model", model, TIRE_MODELS)
    f_z = np.asarray(F_z, dtype=float)
    if model == "linear":
        return np.full(f_z.shape, np.inf)
    return np.maximum(np.asarray(mu, dtype=float) * f_z, 0.0)


def peak_slip(model: str, F_z, mu, cornering_stiffness, C=None, E=None):
    r"""Slip angle magnitude where the force of one axle peaks [rad].

    Returns
    -------
    ndarray
        Fiala: :math:`\alpha_{sl} = \arctan(3\mu F_z/C_\alpha)`. Pacejka:
        the :math:`\alpha` where :math:`C\arctan(x) = \pi/2`, the first
        maximum of the sine, with :math:`x = B\alpha - E(B\alpha - \arctan
        B\alpha)`. The linear law: inf.
    """
    check_option("tire model", model, TIRE_MODELS)
    c_alpha = np.asarray(cornering_stiffness, dtype=float)
    if model == "linear":
        return np.full(np.broadcast_shapes(np.shape(F_z), c_alpha.shape), np.inf)
    if model == "fiala":
        return derived.fiala_sliding_angle(F_z, mu, c_alpha)
    b = pacejka_stiffness_factor(c_alpha, F_z, mu, C)
    return _magic_argument_inverse(np.tan(np.pi / (2 * np.asarray(C, dtype=float))), b, E)


def _magic_argument_inverse(x, b, e):
    r"""The :math:`\alpha \ge 0` with :math:`B\alpha - E(B\alpha - \arctan B\alpha) = x \ge 0`.

    With :math:`u = B\alpha`, :math:`g(u) = (1 - E)u + E\arctan u` rises with
    a slope between :math:`\min(1, 1 - E)` and :math:`\max(1, 1 - E)` (E < 1),
    which brackets the root; Newton steps kept inside the bracket converge.
    """
    x, b, e = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (x, b, e)))
    lo = x / np.maximum(1.0, 1.0 - e)
    hi = x / np.minimum(1.0, 1.0 - e)
    u = 0.5 * (lo + hi)
    for _ in range(100):
        g = (1 - e) * u + e * np.arctan(u) - x
        lo = np.where(g < 0, u, lo)
        hi = np.where(g > 0, u, hi)
        step = g / ((1 - e) + e / (1 + u * u))
        new = u - step
        new = np.where((new >= lo) & (new <= hi), new, 0.5 * (lo + hi))
        if np.all(np.abs(new - u) <= 4 * np.finfo(float).eps * np.abs(new)):
            u = new
            break
        u = new
    return u / b


def slip_for_force(model: str, force, F_z, mu, cornering_stiffness, C=None, E=None):
    r"""Slip angle magnitude that gives a force magnitude, below the peak [rad].

    The inverse of :func:`lateral_force` on the rising branch:
    :math:`|\alpha|` in :math:`[0, \alpha_{peak}]` with
    :math:`|F_y(\alpha)| =` ``force``.

    Parameters
    ----------
    model : {'linear', 'fiala', 'pacejka'}
        The law.
    force : array_like
        Force magnitude [N], 0 <= force <= :func:`peak_force`.
    F_z, mu, cornering_stiffness, C, E
        As :func:`lateral_force` (``F_z`` > 0).

    Returns
    -------
    ndarray
        :math:`|\alpha|` [rad]; nan for a force above the peak.

    Notes
    -----
    Fiala: :math:`|F_y|/(\mu F_z) = 1 - (1 - s)^3` with :math:`s =
    \tan|\alpha|/\tan\alpha_{sl}`, so :math:`s = 1 - (1 - n)^{1/3}`
    (computed as ``-expm1(log1p(-n)/3)``, exact for small n). Pacejka:
    :math:`x = \tan(\arcsin(n)/C)`, then :math:`B\alpha - E(B\alpha -
    \arctan B\alpha) = x` by safeguarded Newton steps.
    """
    check_option("tire model", model, TIRE_MODELS)
    f = np.asarray(force, dtype=float)
    c_alpha = np.asarray(cornering_stiffness, dtype=float)
    if model == "linear":
        return f / c_alpha
    f_z = np.asarray(F_z, dtype=float)
    mu = np.asarray(mu, dtype=float)
    n = f / (mu * f_z)
    with np.errstate(invalid="ignore", divide="ignore"):  # log1p(-1) = -inf at the peak
        if model == "fiala":
            s = -np.expm1(np.log1p(-np.minimum(n, 1.0)) / 3)
            out = np.arctan(s * 3 * mu * f_z / c_alpha)
        else:
            x = np.tan(np.arcsin(np.minimum(n, 1.0)) / np.asarray(C, dtype=float))
            out = _magic_argument_inverse(x, pacejka_stiffness_factor(c_alpha, f_z, mu, C), E)
    return np.where(n <= 1.0, out, np.nan)


# -- the axles of a vehicle --------------------------------------------------------------

def check_longitudinal_acceleration(params, a_x, cg_height, name: str = "a_x") -> np.ndarray:
    """Validate a longitudinal acceleration for the load transfer [m/s^2].

    Parameters
    ----------
    params : array_like, shape (6,)
        Vehicle parameters.
    a_x : float or array_like
        Longitudinal acceleration of the mass centre [m/s^2].
    cg_height : float or None
        CG height [m]; without it only ``a_x = 0`` has a meaning here.
    name : str
        Argument name for the message.

    Returns
    -------
    ndarray
        ``a_x`` as floats.

    Raises
    ------
    OperatingPointError
        A non-finite ``a_x``, a non-zero one without a CG height, or one that
        lifts an axle off (:math:`-g a_1/h < a_x < g a_2/h`).
    """
    try:
        a = np.asarray(a_x, dtype=float)
    except (TypeError, ValueError):
        raise OperatingPointError(f"{name} must be a number in m/s^2, got {a_x!r}") from None
    if isinstance(a_x, bool | str) or not np.all(np.isfinite(a)):
        raise OperatingPointError(f"{name} must be finite m/s^2, got {a_x!r}")
    if cg_height is None:
        if np.any(a != 0):
            raise OperatingPointError(
                f"{name} = {float(a[a != 0].flat[0])!r} m/s^2 needs load transfer: give the "
                f"tire a cg_height [m], or use {name} = 0")
        return a
    p = np.asarray(params, dtype=float)
    low, high = -GRAVITY * p[1] / cg_height, GRAVITY * p[2] / cg_height
    bad = ~((a > low) & (a < high))
    if np.any(bad):
        raise OperatingPointError(
            f"{name} must be between {low:.6g} and {high:.6g} m/s^2 (beyond, an axle lifts off "
            f"at the CG height {cg_height:g} m), got {float(a[bad].flat[0])!r} m/s^2")
    return a


def axle_loads(params, a_x=0.0, cg_height=None) -> np.ndarray:
    r"""Normal loads of the front and rear axle [N].

    Parameters
    ----------
    params : array_like, shape (..., 6)
        Vehicle parameters (:data:`lazyveh_ctrl.core.conventions.PARAM_NAMES`).
    a_x : array_like
        Longitudinal acceleration of the mass centre [m/s^2], used with
        ``cg_height`` only.
    cg_height : float or None
        CG height :math:`h` [m]; None: static loads.

    Returns
    -------
    ndarray, shape (..., 2)
        :math:`F_{z1} = m(g a_2 - a_x h)/l`, :math:`F_{z2} = m(g a_1 + a_x
        h)/l`; the static split :math:`m g a_2/l`, :math:`m g a_1/l` at
        :math:`a_x = 0` or without ``cg_height``. Not clipped: a load <= 0 is
        a lifted axle.

    Examples
    --------
    >>> axle_loads([1000.0, 1.0, 1.5, 1650.0, 6e4, 6e4]).tolist()
    [5886.0, 3924.0]
    """
    p = np.asarray(params, dtype=float)
    m, a1, a2 = p[..., 0], p[..., 1], p[..., 2]
    ell = a1 + a2
    front, rear = GRAVITY * a2, GRAVITY * a1
    if cg_height is not None:
        shift = np.asarray(a_x, dtype=float) * cg_height
        front, rear = front - shift, rear + shift
    return np.stack(np.broadcast_arrays(m * front / ell, m * rear / ell), axis=-1)


def axle_stiffness(params, a_x=0.0, cg_height=None) -> np.ndarray:
    r"""Cornering stiffness of each axle at its load [N/rad], shape (..., 2).

    :math:`C_{\alpha i} F_{zi}/F_{zi,static}`: the vehicle's values at
    :math:`a_x = 0` (exactly), and proportional to the load otherwise.
    """
    p = np.asarray(params, dtype=float)
    c = p[..., 4:6]
    if cg_height is None:
        return np.broadcast_to(c, np.broadcast_shapes(c.shape, np.shape(a_x) + (2,))).copy()
    a = np.asarray(a_x, dtype=float)[..., None]
    arms = np.stack([-p[..., 2], p[..., 1]], axis=-1)  # F_z/F_z,static = 1 + a_x h/(g arm)
    return c * (1 + a * cg_height / (GRAVITY * arms))


#: Static axle loads and stiffnesses by car (params' bytes and shape, a_x's shape): an
#: ODE right-hand side asks for them at every evaluation. Read-only arrays.
_STATIC_AXLES: dict = {}


def _static_axles(params, a_x):
    p = np.asarray(params, dtype=float)
    key = (p.tobytes(), p.shape, np.shape(a_x))
    hit = _STATIC_AXLES.get(key)
    if hit is None:
        hit = (axle_loads(p, a_x), axle_stiffness(p, a_x))
        for array in hit:
            array.flags.writeable = False
        if len(_STATIC_AXLES) >= 1024:
            _STATIC_AXLES.clear()
        _STATIC_AXLES[key] = hit
    return hit


def _axle_args(model, params, mu, shape_c, shape_e, cg_height, a_x):
    if cg_height is None:  # the loads do not depend on a_x: computed once per car
        loads, stiffness = _static_axles(params, a_x)
    else:
        loads = axle_loads(params, a_x, cg_height)
        stiffness = axle_stiffness(params, a_x, cg_height)
    c = None if shape_c is None else np.asarray(shape_c, dtype=float)
    e = None if shape_e is None else np.asarray(shape_e, dtype=float)
    if model == "pacejka" and (c is None or e is None or mu is None):
        raise VehicleParameterError("the pacejka tire law needs mu, shape_c and shape_e")
    if model == "fiala" and mu is None:
        raise VehicleParameterError("the fiala tire law needs mu")
    return loads, stiffness, c, e


def axle_forces(model: str, params, alpha, *, mu=None, shape_c=None, shape_e=None,
                cg_height=None, a_x=0.0) -> np.ndarray:
    r"""Lateral forces of the front and rear axle [N].

    Parameters
    ----------
    model : {'linear', 'fiala', 'pacejka'}
        The law of both axles.
    params : array_like, shape (6,)
        Vehicle parameters.
    alpha : array_like, shape (..., 2)
        Slip angles :math:`\alpha_1, \alpha_2` [rad], eqs. (1.2), (1.6).
    mu : float, optional
        Friction coefficient (``'fiala'``, ``'pacejka'``).
    shape_c, shape_e : (float, float), optional
        Magic Formula C and E of the front and rear axle (``'pacejka'``).
    cg_height : float, optional
        CG height [m] for the load transfer.
    a_x : array_like
        Longitudinal acceleration [m/s^2], broadcast against ``alpha[..., 0]``.

    Returns
    -------
    ndarray, shape (..., 2)
        :math:`F_{y1}, F_{y2}`; see :meth:`Tire.law_params` for the keywords
        of a :class:`Tire`.
    """
    loads, stiffness, c, e = _axle_args(model, params, mu, shape_c, shape_e, cg_height, a_x)
    return lateral_force(model, alpha, loads, mu, stiffness, c, e)


def axle_slopes(model: str, params, alpha, *, mu=None, shape_c=None, shape_e=None,
                cg_height=None, a_x=0.0) -> np.ndarray:
    r"""Slopes :math:`\partial F_{yi}/\partial\alpha_i` of both axles [N/rad], shape (..., 2).

    Arguments as :func:`axle_forces`.
    """
    loads, stiffness, c, e = _axle_args(model, params, mu, shape_c, shape_e, cg_height, a_x)
    return lateral_force_slope(model, alpha, loads, mu, stiffness, c, e)


def axle_peak_forces(model: str, params, *, mu=None, shape_c=None, shape_e=None,
                     cg_height=None, a_x=0.0) -> np.ndarray:
    """Largest force magnitude of each axle [N], shape (..., 2); inf for the linear law."""
    loads, _, _, _ = _axle_args(model, params, mu, shape_c, shape_e, cg_height, a_x)
    return peak_force(model, loads, mu)


def axle_peak_slips(model: str, params, *, mu=None, shape_c=None, shape_e=None,
                    cg_height=None, a_x=0.0) -> np.ndarray:
    """Slip angle magnitude of each axle's peak [rad], shape (..., 2); inf for the linear law."""
    loads, stiffness, c, e = _axle_args(model, params, mu, shape_c, shape_e, cg_height, a_x)
    return peak_slip(model, loads, mu, stiffness, c, e)


def axle_slips_for_forces(model: str, params, forces, *, mu=None, shape_c=None, shape_e=None,
                          cg_height=None, a_x=0.0) -> np.ndarray:
    """Slip angle magnitudes that give force magnitudes on each axle [rad], shape (..., 2).

    ``forces`` has shape (..., 2), each within [0, the axle's peak]; nan
    above the peak (see :func:`slip_for_force`).
    """
    loads, stiffness, c, e = _axle_args(model, params, mu, shape_c, shape_e, cg_height, a_x)
    return slip_for_force(model, forces, loads, mu, stiffness, c, e)
