r"""Stability margins of the steering loop, broken at the commanded steer (issue 20, item 4).

The loop of a law with LQR feedback, linearised about the road (the
path-error model of :func:`lazyveh_ctrl.steering.path_error_model`), broken at
the commanded steer :math:`\delta_{cmd}` that enters the actuator:

.. math::

    L(s) = T_c(s)\,K_e\,G_e(s)\,\frac{1}{\tau_s s + 1}\,e^{-sT_d},\qquad
    T_c(s) = \frac{1}{1 + K_a (sI - A_a)^{-1} B_a},

with :math:`G_e = (sI - A_e)^{-1}B_e` the path errors per rad of wheel steer,
:math:`K_e` the gain on them, :math:`T_d, \tau_s` the loop's actuator and
:math:`T_c` the controller's own model of the actuator
(:math:`K_a, A_a, B_a`; 1 for a design on the path errors alone,
:func:`lazyveh_ctrl.steering.lqr_gain`). The loop closes as
:math:`\delta_{cmd} = -L\,\delta_{cmd}`.

* The gain and phase margins are :func:`control.stability_margins` of
  :math:`L` with the delay as :func:`control.pade` of a stated order.
* The **delay margin** :math:`T_{max}` is the largest extra delay at the steer
  for which the closed loop stays stable. A delay leaves :math:`|L|` as it is
  and turns the phase by :math:`-\omega T`, so with :math:`L_0 = L e^{sT_d}`
  (rational) stable in closed loop, the loop loses stability first at the
  gain crossover :math:`\omega_i` (:math:`|L_0(j\omega_i)| = 1`) whose phase
  margin :math:`\varphi_i` of :math:`L_0` is used up first:

  .. math:: T_{max} = \min_i \frac{\varphi_i}{\omega_i} - T_d,

  exact, with no Pade approximant (:math:`\varphi_i` in :math:`[0, 2\pi)`),
  over the crossovers where :math:`|L_0|` falls through 1 (roots cross into the
  right half plane there, and back where it rises).
"""

from __future__ import annotations

import dataclasses
import math

import control as ct
import numpy as np

from .actuator import PADE_ORDER, Actuator, check_pade_order
from .core.conventions import finite_or_none
from .core.reprs import short_repr
from .plant import check_speed
from .steering import LQRDesign, lqr_schedule, path_error_model
from .vehicle import Vehicle

__all__ = ["LoopMargins", "loop_gain", "loop_margins"]


def loop_gain(vehicle: Vehicle, v_x, *, design: LQRDesign | None = None,
              actuator: Actuator | None = None, plant: Vehicle | None = None
              ) -> ct.StateSpace:
    r"""The rational part :math:`L_0(s) = L(s)\,e^{sT_d}` of the loop broken at the steer.

    Parameters
    ----------
    vehicle : Vehicle
        The controller's model (the design's default).
    v_x : float
        Speed [m/s].
    design : LQRDesign, optional
        The gains; default :func:`lazyveh_ctrl.steering.lqr_schedule` of
        ``vehicle`` that knows ``actuator``.
    actuator : Actuator, optional
        The loop's actuator (its lag enters :math:`L_0`, its delay the
        margins); default the plant's.
    plant : Vehicle, optional
        The car in the loop; default ``vehicle``.

    Returns
    -------
    control.StateSpace
        Input ``delta_cmd``, output ``delta_fb`` [rad]: the module's
        :math:`T_c K_e G_e/(\tau_s s + 1)`.
    """
    v = check_speed(v_x, single=True)
    plant = plant or vehicle
    act = plant.actuator if actuator is None else actuator
    design = design or lqr_schedule(vehicle, actuator=act)
    k = design.gain(v)
    err = path_error_model(plant, v)
    kg = ct.ss(err.A, err.B, k[None, :4], 0.0)
    if design.integral:
        # the integral action: the state int e_y dt, its gain last
        a = np.block([[err.A, np.zeros((4, 1))], [np.eye(1, 5)[:, :4], np.zeros((1, 1))]])
        kg = ct.ss(a, np.vstack([err.B, [[0.0]]]), np.append(k[:4], k[-1])[None, :], 0.0)
    if act.tau_s > 0:
        kg = kg * ct.ss(-1.0 / act.tau_s, 1.0 / act.tau_s, 1.0, 0.0)
    model = design.actuator_model()
    if model is not None:
        # the controller's own model of the actuator, driven by its feedback steer
        kg = ct.feedback(ct.ss([], [], [], 1.0),
                         ct.ss(model.A, model.B, k[None, 4:4 + design.model_states], 0.0)) * kg
    return ct.ss(kg.A, kg.B, kg.C, kg.D, inputs=["delta_cmd"], outputs=["delta_fb"],
                 name=f"loop_vx_{v:g}".replace(".", "p"))


@dataclasses.dataclass(frozen=True)
class LoopMargins:
    r"""Margins of the steering loop at each speed (:func:`loop_margins`).

    Attributes
    ----------
    v_x : ndarray
        Speeds [m/s].
    gain_margin : ndarray
        Gain margin [-]: the smallest factor > 1 on :math:`L` (with the Pade
        delay) that destabilises the loop, at a phase crossover above 0 (the
        path errors' double integrator puts one at 0); inf: none.
    phase_margin : ndarray
        Phase margin [deg], of the same.
    gain_crossover : ndarray
        The crossover frequency of the phase margin [rad/s].
    delay_margin : ndarray
        :math:`T_{max}(v_x)`: the largest extra delay at the steer, beyond
        the actuator's :math:`T_d`, at which the closed loop stays stable
        [s], exact (the module's formula); < 0 where the loop is unstable
        with :math:`T_d` already, nan where :math:`L_0` is unstable in closed loop.
    T_d : float
        The actuator's delay in the loop [s].
    pade_order : int
        The Pade order of the delay in the gain and phase margins.
    """

    v_x: np.ndarray
    gain_margin: np.ndarray
    phase_margin: np.ndarray
    gain_crossover: np.ndarray
    delay_margin: np.ndarray
    T_d: float
    pade_order: int

    @property
    def stable(self) -> np.ndarray:
        """Whether the closed loop with the actuator's delay is stable, per speed."""
        return np.asarray(self.delay_margin > 0)

    def to_dict(self) -> dict:
        """The margins as JSON numbers (None for inf or nan), with their units."""
        return {"v_x": finite_or_none(self.v_x), "gain_margin": finite_or_none(self.gain_margin),
                "phase_margin": finite_or_none(self.phase_margin),
                "gain_crossover": finite_or_none(self.gain_crossover),
                "delay_margin": finite_or_none(self.delay_margin), "T_d": self.T_d,
                "pade_order": self.pade_order, "stable": self.stable.tolist(),
                "units": {"v_x": "m/s", "gain_margin": "-", "phase_margin": "deg",
                          "gain_crossover": "rad/s", "delay_margin": "s", "T_d": "s"}}

    def plot(self, ax=None):
        """The margins against :math:`v_x` (:func:`lazyveh_ctrl.plotting.margins.plot_margins`)."""
        from .plotting.margins import plot_margins

        return plot_margins(self, ax=ax)

    def __repr__(self) -> str:
        return short_repr(self, "v_x", "phase_margin", "delay_margin", "T_d")


def _total_delay_margin(l0: ct.StateSpace) -> float:
    r"""The first delay that destabilises the closed loop of ``l0`` [s] (inf: none, nan: unstable).

    Roots cross into the right half plane at the gain crossovers where
    :math:`|L_0|` falls through 1 (at those where it rises they cross back), at
    the delays :math:`(\varphi_i + 2\pi k)/\omega_i`; from a stable loop the
    first crossing is a falling crossover's :math:`\varphi_i/\omega_i`.
    """
    closed = ct.feedback(l0, 1.0)
    if np.max(np.real(closed.poles())) >= 0:
        return math.nan
    _, pm, _, _, wgc, _ = ct.stability_margins(l0, returnall=True)
    pm, wgc = np.atleast_1d(pm), np.atleast_1d(wgc)
    keep = np.isfinite(pm) & (wgc > 0)
    pm, wgc = pm[keep], wgc[keep]
    falling = np.abs(l0(1j * wgc * (1 + 1e-6))) < np.abs(l0(1j * wgc * (1 - 1e-6)))
    if not falling.any():
        return math.inf
    phi = np.mod(np.radians(pm[falling]), 2.0 * np.pi)
    return float(np.min(phi / wgc[falling]))


def _upper_gain_margin(loop) -> float:
    """The smallest gain increase that destabilises (> 1; inf: none), phase crossovers > 0."""
    gm, _, _, wpc, _, _ = ct.stability_margins(loop, returnall=True)
    gm, wpc = np.atleast_1d(gm), np.atleast_1d(wpc)
    up = gm[(wpc > 1e-6) & (gm > 1)]
    return float(np.min(up)) if up.size else math.inf


def loop_margins(vehicle: Vehicle, v_x, *, design: LQRDesign | None = None,
                 actuator: Actuator | None = None, plant: Vehicle | None = None,
                 pade_order: int = PADE_ORDER) -> LoopMargins:
    r"""Gain, phase and delay margins of the loop broken at the steer, at each speed.

    Parameters
    ----------
    vehicle : Vehicle
        The controller's model.
    v_x : float or array_like
        Speeds [m/s].
    design : LQRDesign, optional
        The gains; default :func:`lazyveh_ctrl.steering.lqr_schedule` of
        ``vehicle`` designed with ``actuator`` (pass
        ``lqr_schedule(vehicle)`` for the design that ignores it).
    actuator : Actuator, optional
        The loop's actuator; default the plant's (its limits do not enter).
    plant : Vehicle, optional
        The car in the loop; default ``vehicle``.
    pade_order : int
        Order of :func:`control.pade` of the delay in the gain and phase
        margins, 1 to 10.

    Returns
    -------
    LoopMargins

    Raises
    ------
    ActuatorError
        ``pade_order`` outside 1..10.
    OperatingPointError
        A bad speed.

    Examples
    --------
    >>> from lazyveh_ctrl import Vehicle
    >>> m = loop_margins(Vehicle.from_preset("chapter"), 20.0)
    >>> bool(0.1 < m.delay_margin[0] < 0.12)   # issue 20: about 0.11 s at 20 m/s
    True
    """
    order = check_pade_order(pade_order)
    plant = plant or vehicle
    act = plant.actuator if actuator is None else actuator
    if not isinstance(act, Actuator):
        raise TypeError(f"actuator must be an Actuator or None, got {type(act).__name__}")
    design = design or lqr_schedule(vehicle, actuator=act)
    speeds = np.atleast_1d(np.asarray(v_x, dtype=float))
    rows = []
    for v in speeds:
        l0 = loop_gain(vehicle, float(v), design=design, actuator=act, plant=plant)
        loop = l0
        if act.T_d > 0:
            num, den = ct.pade(act.T_d, order)
            loop = ct.ss(ct.tf(num, den)) * l0
        _, pm, _, _, wgc, _ = ct.stability_margins(loop)
        rows.append((_upper_gain_margin(loop), pm, wgc, _total_delay_margin(l0) - act.T_d))
    gm, pm, wgc, tmax = (np.array(col, dtype=float) for col in zip(*rows, strict=True))
    return LoopMargins(speeds, gm, pm, wgc, tmax, act.T_d, order)
