"""What is drawn over the particles, the same for both back-ends: interface lines, the clock,
the probes' markers, a scale bar, colour bars (field) and a legend. Pillow draws it (it comes
with matplotlib and imageio, and its default font scales: Pillow ≥ 10.1).

Everything but the interface lines and the clock stands still from frame to frame (a colour
bar changes only where its ends start or stop clipping), so it is drawn once onto a
transparent layer, kept as patches, and blended into each frame: the frame pays for a few
small blends, not for drawing text.
"""
from __future__ import annotations

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from .style import MARKER, TEXT


def _font(size: int):
    """DejaVu Sans, which matplotlib ships (Pillow's default font has no Greek: the σ of
    "σ_yy" was drawn as a box), or Pillow's default where it cannot be read."""
    try:
        import matplotlib
        from pathlib import Path
        return ImageFont.truetype(str(Path(matplotlib.get_data_path()) / "fonts" / "ttf"
                                      / "DejaVuSans.ttf"), size)
    except (ImportError, OSError):
        return ImageFont.load_default(size=size)


def _rgb255(c) -> tuple[int, int, int]:
    return tuple(int(round(255 * v)) for v in c)


# how much of what is under a card shows through it: the text reads, the flow stays in view
CARD_ALPHA = 170
CARD = (255, 255, 255, CARD_ALPHA)
LAYERS_KEPT = 8               # still layers cached (a bar's clipped ends make a few)


def text_size(width: int, height: int) -> int:
    """The overlays' text size, px: scaled by the picture's larger side (a wide scene's text
    is as readable as a tall one's: 32 px on a 1920-wide frame), at most a sixth of its
    height so that the clock and the bar fit, and at least 10."""
    return max(10, min(int(round(max(width / 60, height / 32))), height // 6))


def blend(image: np.ndarray, patches) -> None:
    """Each (row, column, RGBA floats) patch over ``image`` (H, W, 3+ uint8), in place, by
    its alpha: where a patch is transparent the picture is unchanged."""
    for y0, x0, rgba in patches:
        h, w = rgba.shape[:2]
        under = image[y0:y0 + h, x0:x0 + w, :3].astype(np.float32)
        a = rgba[..., 3:4]
        image[y0:y0 + h, x0:x0 + w, :3] = (under * (1.0 - a) + 255.0 * rgba[..., :3] * a
                                           + 0.5).astype(np.uint8)


class Overlay:
    def __init__(self, width: int, height: int):
        self.width, self.height = width, height
        self.size = text_size(width, height)
        self.font = _font(self.size)
        self.line_width = max(2, int(round(max(width / 640, height / 240))))
        self._layers: dict = {}

    def draw(self, image: np.ndarray, lines, clock: str | None, *, colour_bars=(),
             legend=None, scale=None, markers=(), scale_corner="top_left",
             labels=()) -> np.ndarray:
        """``image`` with the interface ``lines`` (pixel polylines and colours) over the
        particles, the clock, and the still layer: the probes' ``markers`` ((name, (N, 2)
        pixel points): one point a ring, two a sensor's face), a scale bar for ``scale`` px
        per m (under the clock, or in the ``scale_corner`` bottom_left or bottom_right), the
        colour bars ((label, range, table, log, clipped), one under the other at the top
        right), the legend and ``labels`` ((name, (x, y)): a name centred above the point,
        the walls'); each text on a translucent card (CARD_ALPHA)."""
        out = np.array(image[..., :3])
        if lines:
            pic = Image.fromarray(out)
            d = ImageDraw.Draw(pic)
            for pts, colour in lines:
                d.line([tuple(p) for p in pts], fill=_rgb255(colour), width=self.line_width)
            out = np.array(pic)
        pad = self.size // 2
        below = pad
        if clock:
            patch, below = self._clock(clock, pad)
            blend(out, [patch])
        key = (tuple((name, tuple(np.round(np.asarray(pts, float), 1).ravel()))
                     for name, pts in markers),
               scale, scale_corner, below,
               tuple((label, tuple(r), id(lut), log, tuple(c))
                     for label, r, lut, log, c in colour_bars),
               tuple((name, tuple(colour)) for name, colour in legend or ()),
               tuple((name, tuple(np.round(xy, 1))) for name, xy in labels))
        patches = self._layers.get(key)
        if patches is None:
            patches = self._still(markers, scale, scale_corner, below, colour_bars,
                                  legend or (), pad, labels)
            if len(self._layers) >= LAYERS_KEPT:
                self._layers.pop(next(iter(self._layers)))
            self._layers[key] = patches
        blend(out, patches)
        return out

    # ---------------------------------------------------------------- what changes each frame
    def _clock(self, text: str, pad: int):
        """The clock's patch (on its card) at the top left, and the y under it."""
        x0, y0, x1, y1 = (v + pad for v in self.font.getbbox(text))    # text at (pad, pad)
        box = (max(x0 - pad, 0), max(y0 - pad, 0), min(x1 + pad, self.width),
               min(y1 + pad, self.height))
        layer = Image.new("RGBA", (box[2] - box[0], box[3] - box[1]), CARD)
        ImageDraw.Draw(layer).text((pad - box[0], pad - box[1]), text, fill=_rgb255(TEXT),
                                   font=self.font)
        return (box[1], box[0], np.asarray(layer).astype(np.float32) / 255.0), y1 + pad

    # ---------------------------------------------------------------- what stands still
    def _still(self, markers, scale, corner, below, colour_bars, legend, pad, labels=()):
        """The still layer's patches: (row, column, RGBA floats) of each thing drawn."""
        layer = Image.new("RGBA", (self.width, self.height), (0, 0, 0, 0))
        d, boxes, names = ImageDraw.Draw(layer), [], []
        for name, pts in markers:
            boxes.append(self._marker(d, name, np.asarray(pts, dtype=float), pad, names))
        for name, (x, y) in labels:
            at = (x, y - pad // 2)
            bbox = d.textbbox(at, name, font=self.font, anchor="md")
            if 0 <= bbox[0] and bbox[2] <= self.width and 0 <= bbox[1]:
                boxes.append(self._card(d, bbox, pad // 3))
                d.text(at, name, fill=_rgb255(TEXT), font=self.font, anchor="md")
        if scale:
            boxes.append(self._scale_bar(d, scale, pad, corner, below))
        top = pad
        for bar in colour_bars:
            box = self._colour_bar(layer, d, *bar, pad, top)
            boxes.append(box)
            top = box[3] + pad
        if legend:
            boxes.append(self._legend(d, legend, pad, top))
        rgba = np.asarray(layer).astype(np.float32) / 255.0
        patches = []
        for x0, y0, x1, y1 in boxes:
            x0, y0 = max(int(x0) - 2, 0), max(int(y0) - 2, 0)
            x1 = min(int(np.ceil(x1)) + 3, self.width)
            y1 = min(int(np.ceil(y1)) + 3, self.height)
            if x1 > x0 and y1 > y0:
                patches.append((y0, x0, rgba[y0:y1, x0:x1]))
        return patches

    def _card(self, d, bbox, margin) -> tuple:
        """A translucent white card behind text (CARD_ALPHA of white over what is there), so
        the text reads over particles and walls and they still show; returns its box."""
        x0, y0, x1, y1 = (int(round(v)) for v in bbox)
        box = (max(x0 - margin, 0), max(y0 - margin, 0), min(x1 + margin, self.width),
               min(y1 + margin, self.height))
        if box[2] > box[0] and box[3] > box[1]:
            d.rectangle((box[0], box[1], box[2] - 1, box[3] - 1), fill=CARD)
        return box

    def _marker(self, d, name, pts, pad, labels) -> tuple:
        """A probe: a ring at a point, a thick line along a sensor's face, and its name
        beside on a card unless it would cover a name already drawn (``labels``: their
        boxes); returns the box of all it drew."""
        colour, w = _rgb255(MARKER), 2 * self.line_width
        if len(pts) == 1 or np.allclose(pts[0], pts[-1], atol=1.0):
            r = max(self.size // 3, 4)
            x, y = pts[0]
            shape = (x - r - w, y - r - w, x + r + w, y + r + w)
            d.ellipse([x - r, y - r, x + r, y + r], outline=colour, width=w)
        else:
            shape = (pts[:, 0].min() - w, pts[:, 1].min() - w, pts[:, 0].max() + w,
                     pts[:, 1].max() + w)
            d.line([tuple(p) for p in pts], fill=colour, width=w)
        x, y = pts[:, 0].min(), pts[:, 1].mean()
        anchor = "rm" if x > self.width / 2 else "lm"
        tx = x - 2 * w if anchor == "rm" else pts[:, 0].max() + 2 * w
        bbox = d.textbbox((tx, y), name, font=self.font, anchor=anchor)
        if any(bbox[0] < b[2] and b[0] < bbox[2] and bbox[1] < b[3] and b[1] < bbox[3]
               for b in labels):
            return shape
        labels.append(bbox)
        card = self._card(d, bbox, pad // 3)
        d.text((tx, y), name, fill=colour, font=self.font, anchor=anchor)
        return (min(shape[0], card[0]), min(shape[1], card[1]), max(shape[2], card[2]),
                max(shape[3], card[3]))

    def _scale_bar(self, d, px_per_m, pad, corner="top_left", below=0) -> tuple:
        """A bar of a round length (1, 2 or 5 × 10^k m) about a fifth of the width, with its
        length written above it: under ``below`` at the left (top_left), or at the bottom
        left or right; returns its card's box."""
        want = 0.2 * self.width / px_per_m
        power = 10.0 ** np.floor(np.log10(want))
        length = max((m * power for m in (1, 2, 5) if m * power <= want), default=power)
        bar = length * px_per_m
        label = f"{length:g} m"
        x0 = self.width - 2 * pad - bar if corner == "bottom_right" else 2 * pad
        if corner == "top_left":
            y1 = below + pad // 2 + self.size + pad // 2 + self.line_width
        else:
            y1 = self.height - 2 * pad
        at = (x0, y1 - self.line_width - pad // 2)
        bbox = d.textbbox(at, label, font=self.font, anchor="ld")
        card = self._card(d, (x0, bbox[1], max(x0 + bar, bbox[2]), y1 + self.line_width),
                          pad // 2)
        d.line([(x0, y1), (x0 + bar, y1)], fill=_rgb255(TEXT), width=2 * self.line_width)
        d.text(at, label, fill=_rgb255(TEXT), font=self.font, anchor="ld")
        return card

    def _colour_bar(self, layer, d, label, value_range, lut, log, clipped, pad, top) -> tuple:
        """The colour map under its label, from ``top``, with the range's ends and middle
        (the geometric middle on a ``log`` scale), an end marked ≤ / ≥ where values lay past
        it (``clipped``: below, above); returns its card's box."""
        # the bar at least as wide as its label, so that the label stays in the picture
        label_w = int(np.ceil(d.textlength(label, font=self.font)))
        bar_w, bar_h = max(self.width // 4, 60, label_w), max(self.size // 2, 6)
        x0 = max(self.width - bar_w - 3 * pad, pad)
        y0 = top + self.size + pad // 2
        card = self._card(d, (x0 - pad, top - pad // 2, x0 + bar_w + pad,
                              y0 + bar_h + 2 + self.size + pad // 2), pad // 2)
        ramp = (lut[np.linspace(0, lut.shape[0] - 1, bar_w).astype(int)] * 255).astype(np.uint8)
        rgba = np.concatenate([ramp, np.full((bar_w, 1), 255, np.uint8)], axis=1)
        layer.paste(Image.fromarray(np.repeat(rgba[None], bar_h, axis=0), "RGBA"), (x0, y0))
        d.rectangle([x0 - 1, y0 - 1, x0 + bar_w, y0 + bar_h], outline=_rgb255(TEXT))
        d.text((x0, top - pad // 2), label, fill=_rgb255(TEXT), font=self.font)
        lo, hi = value_range
        mid = float(np.sqrt(lo * hi)) if log else 0.5 * (lo + hi)
        ticks = ((f"{'≤' if clipped[0] else ''}{lo:.3g}", "la", x0),
                 (f"{mid:.3g}", "ma", x0 + bar_w // 2),
                 (f"{'≥' if clipped[1] else ''}{hi:.3g}", "ra", x0 + bar_w))
        for text, anchor, x in ticks:
            d.text((x, y0 + bar_h + 2), text, fill=_rgb255(TEXT), font=self.font, anchor=anchor)
        return card

    def _legend(self, d, entries, pad, top) -> tuple:
        """The entries at the top right from ``top`` down: a swatch and its name each;
        returns its card's box."""
        box = self.size
        widths = [d.textlength(name, font=self.font) for name, _ in entries]
        x0 = self.width - int(max(widths, default=0)) - box - 4 * pad
        card = self._card(d, (x0, top, x0 + box + pad // 2 + int(max(widths, default=0)),
                              top + len(entries) * (box + pad // 2) - pad // 2), pad // 2)
        for k, (name, colour) in enumerate(entries):
            y = top + k * (box + pad // 2)
            d.rectangle([x0, y, x0 + box, y + box], fill=_rgb255(colour) + (255,))
            d.text((x0 + box + pad // 2, y), name, fill=_rgb255(TEXT), font=self.font)
        return card
