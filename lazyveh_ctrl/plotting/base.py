"""What every plot function shares: its result type, new axes, where an ICR is drawn."""

from __future__ import annotations

import dataclasses

import matplotlib.pyplot as plt
import numpy as np

__all__ = ["PlotResult", "drawable_icr", "new_axes"]


@dataclasses.dataclass
class PlotResult:
    """Figure, axes and artists of a plot (the one result type of :mod:`lazyveh_ctrl.plotting`).

    Attributes
    ----------
    figure : matplotlib.figure.Figure
    axes : matplotlib.axes.Axes or ndarray of Axes
        The axes drawn in (an array for multi-panel plots).
    artists : dict
        Artists by role, e.g. ``'locus'``, ``'surface'``, ``'road'``, ``'path'``,
        ``'icr'``; each a list of artists or one artist.
    """

    figure: object
    axes: object
    artists: dict

    @property
    def ax(self):
        """The axes of a single-panel plot (the same object as :attr:`axes`)."""
        return self.axes


def new_axes(ax=None, **subplots_kw):
    """``(figure, ax)``: the given axes and their figure, or a new figure's axes."""
    if ax is None:
        fig, ax = plt.subplots(**subplots_kw)
        return fig, ax
    return ax.figure, ax


def drawable_icr(x_0, y_0, kappa, kappa_scale):
    r"""The ICR path where it is drawn, nan elsewhere.

    The ICR runs off to infinity on straights (:math:`\kappa \to 0`, eqs.
    1.41-1.42), which would swamp any plot. Every figure draws it where it is
    finite and the car turns at least a tenth as tightly as ``kappa_scale``
    (the road's tightest curvature, or the largest of the path's).

    Parameters
    ----------
    x_0, y_0 : array_like
        ICR coordinates [m].
    kappa : array_like
        Path curvature of the car at the same samples [1/m].
    kappa_scale : float
        Reference curvature [1/m].

    Returns
    -------
    x_0, y_0 : ndarray
        Copies with nan where the ICR is not drawn.
    """
    x_0, y_0 = np.asarray(x_0, dtype=float), np.asarray(y_0, dtype=float)
    ok = np.isfinite(x_0) & np.isfinite(y_0) & (np.abs(kappa) >= 0.1 * abs(kappa_scale))
    return np.where(ok, x_0, np.nan), np.where(ok, y_0, np.nan)
