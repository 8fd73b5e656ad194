"""The standard figure of a Result: force against desired, position against desired, torques."""

from __future__ import annotations

import contextlib
from pathlib import Path
from typing import TYPE_CHECKING, Iterator

import numpy as np

from .._io import open_new
from .metrics import normal_force

if TYPE_CHECKING:  # pragma: no cover
    from ..sim.result import Result


def plot_result(result: "Result", path: str | Path | None = None):
    """Draw the standard figure; save it as PNG at ``path`` (never overwriting) if given.

    Returns the matplotlib Figure.
    """
    import matplotlib

    if path is not None:
        matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    # made at the resolution it is saved at: see drawn_at_png_dpi
    fig, axes = plt.subplots(3, 1, figsize=(8, 8), sharex=True, dpi=None if path is None else PNG_DPI)
    t = result.t
    prim = result.metadata.get("primary") or {}
    ax = axes[0]
    if prim:
        n = np.asarray(prim["normal"], dtype=float)
        ax.plot(t, normal_force(result[f"h_true_{prim['contact']}"], n), label="contact force (true)")
        for name in result.metadata.get("force_sensors", []):
            ax.plot(t, normal_force(result[f"h_meas_{name}"], n), lw=0.8, alpha=0.7, label=f"measured ({name})")
        ax.plot(t, normal_force(result["h_d"], n), "k--", label="desired")
        ax.set_ylabel("normal force [N]")
    else:
        for name in result.columns:
            if name.startswith("h_true_"):
                ax.plot(t, np.linalg.norm(result[name][:, :3], axis=1), label=name[7:])
        ax.set_ylabel("|f| [N]")
    if ax.get_legend_handles_labels()[0]:
        ax.legend(loc="best", fontsize=8)
    ax.grid(True, alpha=0.3)

    ax = axes[1]
    frame = prim.get("frame") or next(iter(result.metadata.get("log_frames", [])), None)
    if frame and f"p_{frame}" in result:
        p = result[f"p_{frame}"]
        for i, lab in enumerate("xyz"):
            line = ax.plot(t, p[:, i], label=f"{lab}")[0]
            ax.plot(t, result["p_d"][:, i], "--", color=line.get_color(), lw=0.8)
        ax.set_ylabel(f"position of {frame} [m]\n(dashed: desired)")
        ax.legend(loc="best", fontsize=8)
    ax.grid(True, alpha=0.3)

    ax = axes[2]
    tau = result["tau_applied"]
    for i in range(tau.shape[1]):
        ax.plot(t, tau[:, i], label=f"τ{i + 1}")
    ax.set_ylabel("applied torque [N m]")
    ax.set_xlabel("time [s]")
    ax.legend(loc="best", fontsize=8, ncol=4)
    ax.grid(True, alpha=0.3)
    title = result.metadata.get("scenario_name")
    if title:
        fig.suptitle(title)
    tight_layout(fig)
    if path is not None:
        save_figure(fig, path)
    return fig


#: [dots per inch] the resolution of every PNG the project writes
PNG_DPI = 110
#: zlib's level for the PNGs (0-9; the PNG encoder's default is 6): the pixels are the same
#: at every level; on the figures of ``forcecontrol reproduce``, 3 encodes them in 60 % of
#: the time of 6 for files 9 % larger, and levels below 3 are no faster
PNG_COMPRESS_LEVEL = 3


@contextlib.contextmanager
def drawn_at_png_dpi() -> Iterator[None]:
    """Figures made within are made at :data:`PNG_DPI` (the rcParam ``figure.dpi``, restored
    on exit), the resolution :func:`save_figure` writes them at.

    Why: a figure laid out at one resolution and saved at another is measured twice, text by
    text: the text extents ``tight_layout`` measured (and the mathtext of log-axis tick labels
    it parsed) are cached per renderer and resolution, and ``savefig`` at another resolution
    makes a new renderer and measures (and parses) them all again. Made at the resolution it
    is saved at, a figure is laid out with the extents it is drawn with, which the drawing
    reuses: the same figure, laid out for the pixels it has (over the 46 figures of
    ``forcecontrol reproduce``: 6 % less time)."""
    import matplotlib

    with matplotlib.rc_context({"figure.dpi": PNG_DPI}):
        yield


def tight_layout(fig) -> None:
    """``fig.tight_layout()``, the legends placed inside their own axes left out of what it
    measures.

    A legend at one of its axes' named locations ("best" included), with no
    ``bbox_to_anchor`` of its own and a non-negative ``borderaxespad``, lies within the
    axes' box, which the layout measures anyway: measuring it too costs its placement (for
    "best", a search over the plotted data) and its text's layout, and changes nothing
    while it fits in its axes (on the 46 figures of ``forcecontrol reproduce``: the same
    PNG bytes, in about 5 % less time). A legend too large for its axes spills over their
    edge either way; it is then given no room of its own in the figure's margins. Every
    other legend (anchored elsewhere, placed by coordinates, pushed outward) is measured."""
    inside = [legend for ax in fig.axes
              if (legend := ax.get_legend()) is not None and _inside_its_axes(legend, ax)]
    for legend in inside:
        legend.set_in_layout(False)
    try:
        fig.tight_layout()
    finally:
        for legend in inside:
            legend.set_in_layout(True)


def _inside_its_axes(legend, ax) -> bool:
    """Whether ``legend`` is placed inside ``ax`` by construction: in the layout, anchored to
    the axes' own box at a named location code (matplotlib keeps the code as ``_loc``; a
    version that does not leaves every legend measured) and padded inward."""
    loc = getattr(legend, "_loc", None)
    return (legend.get_in_layout() and legend.get_bbox_to_anchor() is ax.bbox
            and isinstance(loc, int) and not isinstance(loc, bool) and getattr(legend, "borderaxespad", -1.0) >= 0.0)


def save_figure(fig, path: str | Path) -> None:
    """Write ``fig`` as PNG to a new file (never overwriting) and close it.

    A figure laid out once by ``tight_layout`` keeps a placeholder layout engine, for which
    ``savefig`` would draw the whole figure once more (without output) before drawing it;
    that placeholder lays nothing out, so it is removed first: the same pixels, one draw."""
    import matplotlib
    import matplotlib.pyplot as plt
    from matplotlib.layout_engine import PlaceHolderLayoutEngine

    try:
        if (isinstance(fig.get_layout_engine(), PlaceHolderLayoutEngine) and not matplotlib.rcParams["figure.autolayout"]
                and not matplotlib.rcParams["figure.constrained_layout.use"]):
            fig.set_layout_engine(None)  # with both rcParams off: no engine at all
        with open_new(path, "xb") as fh:
            fig.savefig(fh, format="png", dpi=PNG_DPI, pil_kwargs={"compress_level": PNG_COMPRESS_LEVEL})
    finally:
        plt.close(fig)
