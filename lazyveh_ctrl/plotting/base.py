"""What every plot function shares: its result type, its axes, where an ICR is drawn."""

from __future__ import annotations

import control as ct
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.layout_engine import ConstrainedLayoutEngine
from matplotlib.lines import Line2D

from ..errors import OptionError

__all__ = ["PlotResult", "axes_grid", "drawable_icr", "new_axes", "spread_labels"]


def _line_artists(artists) -> list:
    """Every Line2D in ``artists`` (nested dicts, lists, tuples), in order, once each."""
    out, seen, todo = [], set(), [artists]
    while todo:
        item = todo.pop(0)
        if isinstance(item, dict):
            todo[:0] = list(item.values())
        elif isinstance(item, (list, tuple)):
            todo[:0] = list(item)
        elif isinstance(item, Line2D) and id(item) not in seen:
            seen.add(id(item))
            out.append(item)
    return out


class PlotResult(ct.ControlPlot):
    """python-control's :class:`control.ControlPlot`, with the artists by role.

    Every plot function of :mod:`lazyveh_ctrl.plotting` returns one. It is
    a ``ControlPlot`` (``isinstance(res, ct.ControlPlot)``), so what works
    on the result of ``ct.bode_plot`` works here: ``res.figure``,
    ``res.axes[i, j]``, ``res.lines[i, j]``, ``res.legend[i, j]`` and
    ``res.set_plot_title("...")``.

    Parameters
    ----------
    figure : matplotlib.figure.Figure
    axes : matplotlib.axes.Axes or array of Axes
        The panels, in the figure's layout (a column of panels has shape
        ``(n, 1)``); stored as a 2-D array.
    artists : dict
        Artists by role.
    lines : ndarray of list of Line2D, optional
        Default: the Line2D objects of ``artists``, grouped by the panel
        they are drawn in.
    legend : ndarray of Legend, optional
        Default: each panel's legend (None where it has none).

    Attributes
    ----------
    figure : matplotlib.figure.Figure
    axes : ndarray of matplotlib.axes.Axes, 2-D
        The panels (python-control's ``axes``: a single-panel plot has
        shape ``(1, 1)``).
    lines : ndarray of list of matplotlib.lines.Line2D
        The lines drawn in each panel, the shape of ``axes``.
    legend : ndarray of matplotlib.legend.Legend or None
        The legend of each panel, the shape of ``axes``.
    artists : dict
        Artists by role, e.g. ``'locus'``, ``'surface'``, ``'road'``,
        ``'path'``, ``'icr'``; each a list of artists or one artist (the
        roles of each function are in its docstring).
    """

    def __init__(self, figure, axes, artists: dict, *, lines=None, legend=None):
        axes = np.atleast_2d(np.asarray(axes, dtype=object))
        if lines is None:
            lines = np.empty(axes.shape, dtype=object)
            for idx in np.ndindex(axes.shape):
                lines[idx] = []
            where = {id(a): idx for idx, a in np.ndenumerate(axes)}
            for line in _line_artists(artists):
                idx = where.get(id(line.axes))
                if idx is not None:
                    lines[idx].append(line)
        if legend is None:
            legend = np.empty(axes.shape, dtype=object)
            for idx, a in np.ndenumerate(axes):
                legend[idx] = a.get_legend()
        super().__init__(lines, axes, figure, legend)
        self.artists = artists

    def set_plot_title(self, title: str, frame: str = "axes") -> None:
        """Set the figure's title (python-control's ``ControlPlot.set_plot_title``).

        python-control centres the title over the axes by re-running the
        tight layout; a figure with the constrained layout keeps its layout
        and gets the title centred on the figure.

        Parameters
        ----------
        title : str
        frame : {'axes', 'figure'}
        """
        if isinstance(self.figure.get_layout_engine(), ConstrainedLayoutEngine):
            frame = "figure"
        super().set_plot_title(title, frame=frame)

    @property
    def ax(self):
        """The first panel, ``axes[0, 0]`` (the only one of a single-panel plot)."""
        return self.axes[0, 0]

    def __repr__(self) -> str:
        return (f"<PlotResult: {self.axes.shape[0]} x {self.axes.shape[1]} axes, "
                f"artists {', '.join(map(repr, self.artists))}>")


def axes_grid(ax, shape: tuple[int, int], **subplots_kw):
    """``(figure, axes)``: the given axes as an array of ``shape``, or a new figure's.

    The ``ax=`` rule of every plot function (python-control's): ``ax`` is
    None (a new figure with ``plt.subplots(*shape, **subplots_kw)``), one
    Axes for a single panel, or an array (any nesting) of as many Axes as
    the plot has panels.

    Parameters
    ----------
    ax : matplotlib.axes.Axes, array of Axes or None
    shape : (int, int)
        Rows and columns of panels.
    **subplots_kw
        Passed to :func:`matplotlib.pyplot.subplots` for a new figure.

    Returns
    -------
    figure : matplotlib.figure.Figure
    axes : ndarray of Axes, shape ``shape``

    Raises
    ------
    OptionError
        ``ax`` holds another number of Axes.
    """
    if ax is None:
        return plt.subplots(*shape, squeeze=False, **subplots_kw)
    grid = np.atleast_1d(np.asarray(ax, dtype=object))
    n = int(np.prod(shape))
    if grid.size != n:
        raise OptionError(f"ax must be {'one Axes' if n == 1 else f'{n} Axes'} "
                          f"(panels {shape[0]} x {shape[1]}), got {grid.size}")
    return grid.flat[0].figure, grid.reshape(shape)


def new_axes(ax=None, **subplots_kw):
    """``(figure, ax)`` of a single-panel plot: :func:`axes_grid` with one panel."""
    fig, grid = axes_grid(ax, (1, 1), **subplots_kw)
    return fig, grid[0, 0]


def _renderer(fig):
    fig.draw_without_rendering()  # places the axes (constrained layout) and the texts
    get = getattr(fig.canvas, "get_renderer", None)
    return get() if get is not None else fig._get_renderer()


#: Offsets [points] tried in turn for a label that would overlap one placed before it.
_LABEL_OFFSETS = ((4, 4), (4, -12), (4, 16), (4, -24), (4, 28), (4, -36), (4, 40))


def spread_labels(fig, labels, avoid=()) -> None:
    """Move each annotation that overlaps one placed before it, or hide it.

    Labels along a curve crowd where the curve bunches up (the poles near
    the origin of an oversteer car): each label is tried at a few offsets
    in turn, alternately above and below its point, and hidden if none is
    free.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    labels : sequence of matplotlib.text.Annotation
        Annotations with ``textcoords='offset points'``, in order of
        priority.
    avoid : sequence of matplotlib.artist.Artist
        Other artists (a legend) the labels keep off.
    """
    renderer = _renderer(fig)
    taken = [a.get_window_extent(renderer) for a in avoid if a is not None]
    for label in labels:
        for offset in _LABEL_OFFSETS:
            label.xyann = offset
            box = label.get_window_extent(renderer)
            if not any(box.overlaps(other) for other in taken):
                taken.append(box)
                break
        else:
            label.xyann = _LABEL_OFFSETS[0]
            label.set_visible(False)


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
