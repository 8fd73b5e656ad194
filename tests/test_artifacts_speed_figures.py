"""The figures are made at the resolution they are written at (analysis/plots.py): the PNG has
PNG_DPI pixels per inch, the layout computed for those pixels keeps every text inside the
figure (nothing clipped), and the resolution asked for is restored after."""

from __future__ import annotations

import matplotlib
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from PIL import Image

from forcecontrol.analysis.plots import PNG_DPI, drawn_at_png_dpi, plot_result
from forcecontrol.sim.result import Column, Result

matplotlib.use("Agg")


def _result() -> Result:
    """A short record with the columns the standard figure draws, tick labels of several widths."""
    t = np.linspace(0.0, 2.0, 401)
    wrench = np.zeros((t.size, 6))
    wrench[:, 2] = -12.5 * (1.0 - np.exp(-5.0 * t))
    p = np.column_stack([0.4 + 1e-4 * np.sin(t), -0.0002 * t, 0.3 + 0.0 * t])
    tau = np.column_stack([100.0 * np.cos(3.0 * t), -2500.0 * t, 0.001 * t])
    columns = {"h_true_table": Column(wrench, "N, N m", tuple("xyzabc")),
               "h_d": Column(np.tile([0.0, 0.0, -10.0, 0.0, 0.0, 0.0], (t.size, 1)), "N, N m", tuple("xyzabc")),
               "p_tool": Column(p, "m", tuple("xyz")), "p_d": Column(p + 1e-3, "m", tuple("xyz")),
               "tau_applied": Column(tau, "N m", ("1", "2", "3"))}
    meta = {"primary": {"normal": [0.0, 0.0, -1.0], "contact": "table", "frame": "tool"},
            "scenario_name": "a figure's title"}
    return Result(t=t, columns=columns, metadata=meta)


def test_the_standard_figure_has_png_dpi_pixels_per_inch_and_every_text_inside_it(tmp_path):
    fig = plot_result(_result(), tmp_path / "figure.png")
    width_in, height_in = fig.get_size_inches()
    with Image.open(tmp_path / "figure.png") as png:
        assert png.size == (round(width_in * PNG_DPI), round(height_in * PNG_DPI))
    renderer = FigureCanvasAgg(fig).get_renderer()  # saving closed the figure: a canvas of its own to measure on
    drawn = fig.get_tightbbox(renderer)  # [in] everything the figure draws: tick labels, labels, legends, title
    assert 0.0 <= drawn.x0 and drawn.x1 <= width_in and 0.0 <= drawn.y0 and drawn.y1 <= height_in, drawn
    assert drawn.width > 0.9 * width_in and drawn.height > 0.9 * height_in  # and the layout fills it


def test_figures_made_within_are_at_png_dpi_and_the_resolution_is_restored_after():
    import matplotlib.pyplot as plt

    before = matplotlib.rcParams["figure.dpi"]
    with drawn_at_png_dpi():
        fig = plt.figure()
    try:
        assert fig.dpi == PNG_DPI
        assert matplotlib.rcParams["figure.dpi"] == before
    finally:
        plt.close(fig)


def _laid_out(lay_out, outside: dict | None):
    """A figure of three axes with legends inside them ("best" and fixed places) and, given
    ``outside`` (legend keywords), the first axes' legend placed outside it, laid out by
    ``lay_out``: the axes' positions, each legend's in_layout after, and each legend's
    in_layout while matplotlib's tight_layout measured the figure."""
    import matplotlib.pyplot as plt
    from matplotlib.figure import Figure

    fig, axes = plt.subplots(3, 1, figsize=(6, 6), dpi=PNG_DPI)
    t = np.linspace(0.0, 1.0, 200)
    for k, (ax, loc) in enumerate(zip(axes, ("best", "upper right", "lower left"))):
        for i in range(3):
            ax.plot(t, np.sin((k + 1) * (i + 1) * t), label=f"line {i} of a long label")
        ax.set_ylabel("a quantity [unit]")
        ax.legend(loc=loc, fontsize=8)
    if outside is not None:
        axes[0].legend(fontsize=8, **outside)
    measured: list[list[bool]] = []
    original = Figure.tight_layout

    def spy(self, *args, **kwargs):
        measured.append([ax.get_legend().get_in_layout() for ax in self.axes])
        return original(self, *args, **kwargs)

    Figure.tight_layout = spy
    try:
        lay_out(fig)
        return ([ax.get_position().bounds for ax in axes], [ax.get_legend().get_in_layout() for ax in axes],
                measured)
    finally:
        Figure.tight_layout = original
        plt.close(fig)


OUTSIDE = ({"loc": "upper left", "bbox_to_anchor": (1.01, 1.0)}, {"loc": (1.02, 0.2)}, {"borderaxespad": -12.0})


def test_the_layout_leaves_out_legends_inside_their_axes_and_measures_those_outside():
    """plots.tight_layout gives the axes the positions matplotlib's tight_layout gives them,
    to the last bit, with the legends inside their axes left out while it measures and
    every legend in the layout after; a legend placed outside its axes (anchored elsewhere,
    placed by coordinates, pushed outward by a negative pad) is measured: the axes make
    room for it."""
    from forcecontrol.analysis.plots import tight_layout

    ours, in_layout, measured = _laid_out(tight_layout, None)
    theirs, _, _ = _laid_out(lambda fig: fig.tight_layout(), None)
    assert ours == theirs
    assert in_layout == [True, True, True] and measured == [[False, False, False]]
    for outside in OUTSIDE:
        ours, in_layout, measured = _laid_out(tight_layout, outside)
        theirs, _, _ = _laid_out(lambda fig: fig.tight_layout(), outside)
        assert ours == theirs, outside
        assert in_layout == [True, True, True] and measured == [[True, False, False]], outside
        assert ours[0][2] < _laid_out(tight_layout, None)[0][0][2] - 0.05, outside  # narrower by the legend
