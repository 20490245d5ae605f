"""Figures that show themselves, laid out and drawn once.

Every figure the workbench returns is a `ShownFigure`: a matplotlib
`~matplotlib.figure.Figure` (made without pyplot, so that nothing is kept
in a global registry) that also carries ``_repr_png_``, so that IPython and
Jupyter display it as an image whatever the matplotlib backend, with no
``%matplotlib inline``. Its PNG is `figure_png`'s, the report's own: the
layout run once, the legends placed (`workbench.analysis.figures`), one draw.
"""

from __future__ import annotations

import io
from typing import Any

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .checks import instance_of, positive_number

__all__ = ["DPI", "ShownFigure", "figure_png", "lay_out"]

#: Resolution of the PNG figures [dots per inch].
DPI = 150


def lay_out(figure: Figure, renderer: Any) -> None:
    """Run `figure`'s layout engine once, then let the artists that finish a
    layout (``finishes_layout``: the legends of `place_legends`) do so.

    For a caller that then draws the figure with its layout frozen (one
    layout and one draw, where ``savefig`` would lay out and draw twice).

    Parameters
    ----------
    figure : matplotlib.figure.Figure
        A figure with everything plotted.
    renderer : matplotlib renderer
        The renderer it is measured with (at the output's dpi).
    """
    engine = figure.get_layout_engine()
    if engine is not None:
        engine.execute(figure)
    for artist in figure.artists:
        if getattr(artist, "finishes_layout", False):
            artist.draw(renderer)


def figure_png(figure: Figure, dpi: float = DPI) -> bytes:
    """A figure as PNG bytes (no timestamp: the same figure, the same bytes).

    Parameters
    ----------
    figure : matplotlib.figure.Figure
    dpi : float
        Dots per inch.

    Returns
    -------
    bytes
        The PNG file.

    Raises
    ------
    ArgumentTypeError
        If `figure` is not a matplotlib figure.
    ArgumentError
        If `dpi` is not a positive, finite number.
    """
    instance_of(figure, "figure", Figure, "a matplotlib Figure")
    dpi = positive_number(dpi, "dpi")
    buffer = io.BytesIO()
    engine, own_dpi = figure.get_layout_engine(), figure.dpi
    canvas = FigureCanvasAgg(figure)
    figure.set_dpi(dpi)
    try:
        # one layout and one draw (savefig would lay out in a draw of its own first)
        lay_out(figure, canvas.get_renderer())
        figure.set_layout_engine("none")  # the layout done stays
        canvas.print_png(buffer, metadata={"Software": None})
    finally:
        if engine is not None:
            figure.set_layout_engine(engine)
        figure.set_dpi(own_dpi)
    return buffer.getvalue()


class ShownFigure(Figure):
    """A matplotlib figure that displays itself in IPython and Jupyter.

    Everything of `matplotlib.figure.Figure`, and ``_repr_png_``
    (`figure_png`), which IPython's display asks for whatever the backend.
    """

    def _repr_png_(self) -> bytes:
        return figure_png(self)
