"""Route plots (matplotlib, no display needed)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from hqts.instance import Instance


def plot_routes(
    instance: Instance,
    routes: Sequence[Sequence[int]],
    path: str | Path | None = None,
    title: str | None = None,
    ax: object | None = None,
) -> object:
    """Draw the depot, the customers and every route; save as PNG when ``path`` is given.

    Returns the matplotlib ``Axes`` drawn on.
    """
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
        if path is not None:
            fig.savefig(path)
        plt.close(fig)
    return ax
