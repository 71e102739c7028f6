"""Texts pasted from the last render instead of drawn again: the title
over the panels, the axis labels and the panels' titles are the same from
one run to the next, and matplotlib draws text glyph by glyph, which is
most of the cost of rendering the figure.

A render draws the figure without these texts, checks that the region of
each is the bare background (nothing else drawn there), and then pastes
the pixels it kept of the text, background and text, where the text is
the same at the same place (to the fraction of a pixel), or draws the
text there and keeps its pixels. As the region holds nothing else, the
pixels are those of drawing the figure as usual; when a region does hold
something else, or two regions overlap, the figure is drawn as usual.
"""

import math

import numpy as np
import matplotlib.colors
from matplotlib.transforms import Bbox

# pixels around a text's box that its pasted pixels cover (its glyphs'
# antialiased edges)
_MARGIN = 3


class _StaticTexts:
    """Renders `figure` with the texts `texts` pasted where they have not
    changed (see the module's description).

    Parameters
    ----------
    figure : matplotlib.figure.Figure
        A figure on an Agg canvas.
    texts : list of matplotlib.text.Text
        Texts of the figure that nothing else is drawn over.
    """

    def __init__(self, figure, texts):
        self.figure, self.texts = figure, list(texts)
        self._kept = {}                 # index -> (key, pixels)
        #: how many texts the last render pasted
        self.pasted = 0

    def render(self):
        """Draw the figure on its canvas, every text included."""
        canvas = self.figure.canvas
        shown = [i for i, t in enumerate(self.texts)
                 if t.get_visible() and t.get_text()]
        self._draw_without(shown)
        renderer = canvas.get_renderer()
        boxes = [self._box(self.texts[i], renderer) for i in shown]
        if not (_disjoint(boxes) and self._bare(boxes)):
            self._kept.clear()
            self.pasted = 0
            canvas.draw()               # as matplotlib draws it
            return
        self.pasted = sum(self._paste(i, box, renderer)
                          for i, box in zip(shown, boxes))

    def _draw_without(self, hidden):
        """Draw the figure without the texts of indices `hidden`."""
        for i in hidden:
            self.texts[i].set_visible(False)
        try:
            self.figure.canvas.draw()
        finally:
            for i in hidden:
                self.texts[i].set_visible(True)

    def _paste(self, i, box, renderer):
        """Paste the kept pixels of text `i` into `box` if it has not
        changed (True), else draw it and keep its pixels (False)."""
        canvas, text = self.figure.canvas, self.texts[i]
        key = (text.get_text(), text.get_window_extent(renderer).bounds,
               text.get_rotation(), text.get_color(),
               text.get_fontproperties())
        kept = self._kept.get(i)
        if kept is not None and kept[0] == key:
            canvas.restore_region(kept[1])
            return True
        text.draw(renderer)
        self._kept[i] = (key, canvas.copy_from_bbox(box))
        return False

    def _box(self, text, renderer):
        """The box of `text` and a margin, in whole pixels of the
        figure."""
        ext = text.get_window_extent(renderer)
        width, height = self.figure.canvas.get_width_height()
        return Bbox.from_extents(
            max(0, math.floor(ext.x0) - _MARGIN),
            max(0, math.floor(ext.y0) - _MARGIN),
            min(width, math.ceil(ext.x1) + _MARGIN),
            min(height, math.ceil(ext.y1) + _MARGIN))

    def _bare(self, boxes):
        """Whether the pixels of every box are the figure's background."""
        pixels = np.asarray(self.figure.canvas.buffer_rgba())
        height = pixels.shape[0]
        background = np.round(255 * np.asarray(matplotlib.colors.to_rgba(
            self.figure.get_facecolor()))).astype(np.uint8)
        for box in boxes:
            x0, y0, x1, y1 = (int(v) for v in box.extents)
            region = pixels[height - y1:height - y0, x0:x1]
            if not region.size or not (region == background).all():
                return False
        return True


def _disjoint(boxes):
    """Whether no two of the whole-pixel `boxes` overlap.

    Examples
    --------
    >>> from matplotlib.transforms import Bbox
    >>> a, b = Bbox.from_extents(0, 0, 10, 10), Bbox.from_extents(10, 0, 20, 5)
    >>> _disjoint([a, b]), _disjoint([a, Bbox.from_extents(5, 5, 6, 6)])
    (True, False)
    """
    for k, a in enumerate(boxes):
        for b in boxes[:k]:
            if a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1:
                return False
    return True
