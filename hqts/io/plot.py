"""Route plots (matplotlib, no display needed).

A plot file is written through :func:`hqts.base.atomic.atomic_path`: an existing file is kept or
replaced whole, never left truncated.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from hqts.base.atomic import atomic_path
from hqts.base.errors import InputError
from hqts.model.instance import Instance


def plot_format(path: str | Path) -> str:
    """The image format matplotlib will write for ``path`` (from its suffix; none: PNG).

    Raises
    ------
    InputError
        When matplotlib cannot write that format, so that a run can refuse it up front.
    """
    from matplotlib.backend_bases import FigureCanvasBase

    suffix = Path(path).suffix.lower().lstrip(".")
    if not suffix:
        return "png"
    formats = FigureCanvasBase.get_supported_filetypes()
    if suffix not in formats:
        raise InputError(
            f"cannot write a {suffix!r} image; use one of {', '.join(sorted(formats))}",
            path,
            None,
            "--plot",
        )
    return suffix


def plot_routes(
    instance: Instance,
    routes: Sequence[Sequence[int]],
    path: str | Path | None = None,
    title: str | None = None,
    ax: object | None = None,
) -> object:
    """Draw the depot, the customers and every route; save as PNG when ``path`` is given.

    Returns the matplotlib ``Axes`` drawn on.

    Raises
    ------
    InputError
        When the instance has no coordinates (only matrices): there is nothing to draw.
    """
    if instance.coords is None:
        raise InputError(
            f"{instance.name} has no coordinates (only matrices), so its routes cannot be drawn",
            instance.source,
            None,
            "--plot",
        )
    import matplotlib

    if ax is None:
        matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    fig = None
    if ax is None:
        fig, ax = plt.subplots(figsize=(7, 7), dpi=110)
    xy = instance.coords
    cmap = plt.get_cmap("tab20")
    for k, route in enumerate(r for r in routes if len(r)):
        seq = [0, *route, 0]
        ax.plot(xy[seq, 0], xy[seq, 1], "-", lw=1.2, color=cmap(k % 20), alpha=0.9)  # type: ignore[attr-defined]
    ax.scatter(xy[1:, 0], xy[1:, 1], s=12, c="black", zorder=3)  # type: ignore[attr-defined]
    ax.scatter([xy[0, 0]], [xy[0, 1]], s=90, marker="s", c="red", zorder=4, label="depot")  # type: ignore[attr-defined]
    ax.set_aspect("equal", adjustable="datalim")  # type: ignore[attr-defined]
    if title:
        ax.set_title(title, fontsize=10)  # type: ignore[attr-defined]
    if fig is not None:
        fig.tight_layout()
        try:
            if path is not None:
                fmt = plot_format(path)
                # The temporary name ends in .tmp.<suffix>: name the format explicitly.
                with atomic_path(path) as tmp:
                    fig.savefig(tmp, format=fmt)
        finally:
            plt.close(fig)
    return ax
