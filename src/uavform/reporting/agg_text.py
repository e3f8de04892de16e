"""Text on the Agg canvas measured and rasterised once per process, not once per use.

Text is about a third of the CPU time of the project's figures: the same few hundred strings
(tick values, panel titles, legend entries) recur in every panel of every figure, and
matplotlib measures and rasterises each occurrence anew. Three caches, installed on import:

* **Sizes.** matplotlib caches a text's width, height and descent per renderer, and every
  figure has its own renderer. An Agg measure depends only on the text, the font and the dpi,
  so here one cache serves every figure of the process.
* **Font heights.** Every text's layout looks its font up and reads the font's ascent,
  descent and line gap from its tables again; through the hook matplotlib's layout offers
  renderers (``_get_font_height_metrics``) they are read once per font, size and dpi, with
  matplotlib's own arithmetic (the same floats).
* **Glyph bitmaps** (matplotlib >= 3.11, which rasterises glyph by glyph at the text's
  sub-pixel origin). A text's origin is rounded to whole pixels (at most half a pixel off) and
  its glyphs, rasterised once relative to that origin, are kept for the string, font, size,
  angle and dpi: every later occurrence is a copy of the same bitmaps. Each drawn text is then
  exactly what matplotlib draws at the rounded origin, so a figure's pixels depend on its own
  content only, never on which figures the process drew before it (the figure workers draw
  in any order). Mathtext keeps matplotlib's own path. On import the cache draws a sample text
  beside matplotlib and is installed only if the two agree to the pixel.
"""

from __future__ import annotations

import math

import matplotlib.text as mtext
import numpy as np
from matplotlib.backends import backend_agg
from matplotlib.backends.backend_agg import RendererAgg
from matplotlib.font_manager import FontProperties

CACHE_ENTRIES = 20000  # each cache is emptied beyond this many entries (a long-lived process)


def _remembered(cache: dict, key: tuple, compute):
    """``cache[key]``, computed by ``compute()`` the first time and stored under a copy of the
    key's font properties (they hash by their mutable state: the stored key must not change)."""
    value = cache.get(key)
    if value is None:
        if len(cache) > CACHE_ENTRIES:
            cache.clear()
        value = compute()
        cache[tuple(k.copy() if isinstance(k, FontProperties) else k for k in key)] = value
    return value

_stock_text_metrics = mtext._get_text_metrics_with_cache
_sizes: dict = {}


def _shared_text_metrics(renderer, text, fontprop, ismath, dpi):
    """(width, height, descent) of ``text``: from the process-wide cache for an Agg renderer."""
    if type(renderer) is not RendererAgg:
        return _stock_text_metrics(renderer, text, fontprop, ismath, dpi)
    return _remembered(_sizes, (text, fontprop, ismath, dpi),
                       lambda: renderer.get_text_width_height_descent(text, fontprop, ismath))


_heights: dict = {}
_HEIGHT_TABLES = (("OS/2", "sTypoLineGap", "sTypoAscender", "sTypoDescender"), ("hhea", "lineGap", "ascent", "descent"))


def _font_height_metrics(self, prop):
    """(ascent, descent, line gap) in pixels of the font of ``prop``, as matplotlib's text
    layout computes them from the font's tables; (None, None, None) leaves it to matplotlib."""
    return _remembered(_heights, (prop, self.dpi), lambda: _read_font_heights(prop, self.dpi))


def _read_font_heights(prop, dpi) -> tuple:
    from matplotlib.font_manager import fontManager, get_font

    font = get_font(fontManager._find_fonts_by_props(prop))
    for table_name, gap, ascent, descent in _HEIGHT_TABLES:
        table = font.get_sfnt_table(table_name)
        if table is not None:
            scale = 1 / font.get_sfnt_table("head")["unitsPerEm"] * prop.get_size_in_points() * dpi / 72
            return table[ascent] * scale, -table[descent] * scale, table[gap] * scale
    return None, None, None


_stock_draw_text = RendererAgg.draw_text
_glyph_runs: dict = {}


def _rasterise(renderer, s, prop, angle, antialiased, features, language, flags) -> tuple:
    """The glyphs of ``s`` as matplotlib renders them at the origin (0, 0): a tuple of
    (alpha bitmap, left, rows - top) in pixels, FreeType's y upwards."""
    from matplotlib.ft2font import RenderMode

    font = renderer._prepare_font(prop)
    size = prop.get_size_in_points()
    cos, sin = math.cos(math.radians(angle)), math.sin(math.radians(angle))
    matrix = (0x10000 * np.array([[cos, -sin], [sin, cos]])).round().astype(int)
    mode = RenderMode.NORMAL if antialiased else RenderMode.MONO
    glyphs = []
    for item in font._layout(s, flags=flags, features=features, language=language):
        face = item.ft_object
        face.set_size(size, renderer.dpi)
        # matplotlib's offset at a whole-pixel origin: its integer part only moves the bitmap
        face._set_transform(matrix, [round(0x40 * (item.x * cos - item.y * sin)),
                                     round(0x40 * (item.x * sin + item.y * cos))])
        bitmap = face._render_glyph(item.glyph_index, flags, mode)
        buffer = np.array(bitmap.buffer)  # a copy: the glyph slot is reused by the next render
        if not antialiased:
            buffer *= 0xff
        glyphs.append((buffer, bitmap.left, buffer.shape[0] - bitmap.top))
    return tuple(glyphs)


def _draw_text_cached(self, gc, x, y, s, prop, angle, ismath=False, mtext=None):
    """RendererAgg.draw_text at the whole pixel nearest (x, y), from the glyph cache."""
    if ismath:
        return _stock_draw_text(self, gc, x, y, s, prop, angle, ismath, mtext)
    features = mtext.get_fontfeatures() if mtext is not None else None
    language = mtext.get_language() if mtext is not None else None
    antialiased, flags = gc.get_antialiased(), backend_agg.get_hinting_flag()
    key = (s, prop, angle, self.dpi, antialiased, flags, None if features is None else tuple(features), language)
    try:
        glyphs = _glyph_runs.get(key)
    except TypeError:  # an unhashable language or feature list: matplotlib's own path
        return _stock_draw_text(self, gc, x, y, s, prop, angle, ismath, mtext)
    if glyphs is None:
        glyphs = _remembered(_glyph_runs, key,
                             lambda: _rasterise(self, s, prop, angle, antialiased, features, language, flags))
    left, below = round(x), int(self.height) - round(self.height - y)  # y downwards, as Agg's
    draw = self._renderer.draw_text_image
    for buffer, dx, dy in glyphs:
        draw(buffer, left + dx, below + dy, 0, gc)


def _draws_as_matplotlib() -> bool:
    """Whether the glyph cache draws a text as this matplotlib does at a whole-pixel origin
    (checked once on a small canvas: a matplotlib without the private glyph calls of 3.11, or
    whose calls changed, keeps its own text drawing rather than failing or drawing otherwise)."""

    def pixels(draw) -> np.ndarray:
        renderer = RendererAgg(60, 24, 100)
        gc = renderer.new_gc()
        draw(renderer, gc, 4, 18, "Ag 1.5", FontProperties(size=10), 0.0, False, None)
        gc.restore()
        return np.asarray(renderer.buffer_rgba()).copy()

    try:
        stock = pixels(_stock_draw_text)
        return bool((stock[..., 3] > 0).any()) and np.array_equal(stock, pixels(_draw_text_cached))
    except Exception:  # noqa: BLE001 (any failure of the private calls: matplotlib's own path)
        return False


def install() -> None:
    """Put the caches in place (done on import; calling it again changes nothing)."""
    mtext._get_text_metrics_with_cache = _shared_text_metrics
    if not hasattr(RendererAgg, "_get_font_height_metrics"):  # matplotlib's layout asks for it if present
        RendererAgg._get_font_height_metrics = _font_height_metrics
    if RendererAgg.draw_text is not _draw_text_cached and _draws_as_matplotlib():
        RendererAgg.draw_text = _draw_text_cached


install()
