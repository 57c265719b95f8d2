"""The one way nsil's reports draw: matplotlib headless (Agg), imported only when a plot is
made, and a figure turned into PNG bytes and closed even when drawing fails, so a report's
plot is written atomically with :func:`nsil._atomic.write_bytes` like its JSON."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any


def pyplot() -> Any:
    """``matplotlib.pyplot`` on the Agg backend (no display needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def png(draw: Callable[[Any], None], *subplots: int, figsize: tuple[float, float],
        dpi: int = 110) -> bytes:
    """A figure of ``subplots`` (rows, columns; default one axes) of size ``figsize``
    (inches), drawn by ``draw(axes)`` (the axes as ``plt.subplots`` returns them), laid out
    tight, as PNG bytes."""
    import io

    plt = pyplot()
    fig, axes = plt.subplots(*subplots, figsize=figsize)
    try:
        draw(axes)
        fig.tight_layout()
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=dpi)
    finally:
        plt.close(fig)
    return buf.getvalue()
