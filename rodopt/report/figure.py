"""The figure helpers every plot shares: a headless Agg ``Figure`` (pyplot untouched)
and an atomic write whose format follows the file suffix."""
from __future__ import annotations

import os
from pathlib import Path

from rodopt.atomic import atomic_open

#: resolution of written raster figures, dots per inch
DPI = 120
#: the formats rodopt writes figures in (matplotlib knows more, e.g. pgf, which needs LaTeX)
FORMATS = ("png", "pdf", "svg")


def new_figure(figsize=(7.0, 5.2)):
    """A constrained-layout ``matplotlib.figure.Figure`` on its own Agg canvas."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    fig = Figure(figsize=figsize, dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def save_figure(fig, path) -> None:
    """Write ``fig`` to ``path`` atomically (nothing if ``path`` is None); ``ValueError``
    for a format matplotlib cannot write."""
    if path is None:
        return
    path = Path(os.fspath(path))
    fmt = path.suffix[1:].lower() or "png"
    supported = fig.canvas.get_supported_filetypes()
    if fmt not in supported:
        raise ValueError(f"cannot write {str(path)!r}: unknown image format {fmt!r} "
                         f"(expected one of: {', '.join(sorted(supported))})")
    with atomic_open(path, "wb") as fh:
        fig.savefig(fh, format=fmt, dpi=DPI)
