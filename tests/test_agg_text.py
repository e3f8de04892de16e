"""The process-wide text caches of the Agg canvas (uavform.reporting.agg_text): the same
pixels as matplotlib's own text drawing, whatever was drawn before."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.backends.backend_agg import RendererAgg
from matplotlib.transforms import IdentityTransform

from uavform.reporting import agg_text, canvas

pytestmark = pytest.mark.skipif(RendererAgg.draw_text is not agg_text._draw_text_cached,
                                reason="this matplotlib is not 3.11's: no glyph cache installed")

TEXTS = [("−12.5", 10, 0), ("UAV 3", 9, 0), ("γ [deg]", 10, 90), ("t [s]", 10, 0), ("min distance − r − r_k", 8, 0),
         ("Speed, flight-path angle", 11, 0), ("1000", 10, 30)]


def _pixels(offset: float) -> np.ndarray:
    """A 400 x 200 px figure of TEXTS at whole-pixel positions shifted by ``offset`` px."""
    fig = canvas.free_figure(4.0, 2.0)
    for k, (s, size, angle) in enumerate(TEXTS):
        fig.text(20 + 50 * k + offset, 30 + 20 * k + offset, s, fontsize=size, rotation=angle,
                 transform=IdentityTransform(), color=("C%d" % k))
    fig.text(0.5, 0.9, r"$\gamma_{\max}$ = 10", fontsize=10)  # mathtext: matplotlib's own path
    fig.canvas.draw()
    return np.asarray(fig.canvas.buffer_rgba()).copy()


def test_cached_text_is_matplotlibs_text_at_whole_pixels(monkeypatch):
    cached = _pixels(0.0)
    again = _pixels(0.0)  # every string from the cache now

    def rounded(self, gc, x, y, *args, **kwargs):  # matplotlib's drawing at the whole pixel nearest (x, y)
        return agg_text._stock_draw_text(self, gc, round(x), self.height - round(self.height - y), *args, **kwargs)

    monkeypatch.setattr(RendererAgg, "draw_text", rounded)
    stock = _pixels(0.0)
    assert stock.shape == (200, 400, 4)
    assert (stock[..., :3] < 200).any()  # text was drawn
    assert np.array_equal(cached, stock) and np.array_equal(again, stock)


def test_a_figures_pixels_do_not_depend_on_what_was_drawn_before():
    agg_text._glyph_runs.clear()
    cold = _pixels(0.0)
    shifted = _pixels(0.37)  # the same strings at sub-pixel origins: rounded to whole pixels
    warm = _pixels(0.0)
    assert np.array_equal(cold, warm)
    assert np.array_equal(_pixels(0.37), shifted)
    assert not np.array_equal(cold, _pixels(0.6))  # rounded to the next pixel: drawn one pixel on


def test_text_sizes_are_shared_between_figures():
    agg_text._sizes.clear()
    _pixels(0.0)
    measured = len(agg_text._sizes)
    _pixels(0.0)
    assert measured > 0 and len(agg_text._sizes) == measured


def test_font_heights_are_matplotlibs(monkeypatch):
    """The layout through the font-height cache places every line where matplotlib's own
    reading of the font tables does: the same pixels, multi-line and bold texts included."""
    def drawn() -> np.ndarray:
        fig = canvas.free_figure(3.0, 2.0)
        fig.text(0.1, 0.2, "two lines\nof text", fontsize=9, va="center")
        fig.text(0.6, 0.5, "bold 10", fontsize=10, weight="bold", rotation=90)
        fig.suptitle("Title\nsecond line", fontsize=11)
        fig.canvas.draw()
        return np.asarray(fig.canvas.buffer_rgba()).copy()

    cached = drawn()
    monkeypatch.delattr(RendererAgg, "_get_font_height_metrics")
    assert np.array_equal(cached, drawn())


def test_the_cache_is_installed_only_where_it_draws_as_matplotlib(monkeypatch):
    assert RendererAgg.draw_text is agg_text._draw_text_cached  # this matplotlib: checked on import
    assert agg_text._draws_as_matplotlib()

    def shifted(*args):  # a matplotlib whose glyph offsets meant something else
        return tuple((bitmap, left + 1, below) for bitmap, left, below in agg_text._stock_rasterise(*args))

    def failing(*args):  # a matplotlib whose private calls changed
        raise TypeError("_layout() got an unexpected keyword argument")

    monkeypatch.setattr(agg_text, "_stock_rasterise", agg_text._rasterise, raising=False)
    for broken in (shifted, failing):
        monkeypatch.setattr(agg_text, "_rasterise", broken)
        agg_text._glyph_runs.clear()
        assert not agg_text._draws_as_matplotlib()
    agg_text._glyph_runs.clear()
