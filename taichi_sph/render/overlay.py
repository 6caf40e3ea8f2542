"""What is drawn over the particles, the same for both back-ends: interface lines, the clock,
a colour bar (field) or a legend (phase). Pillow draws it (it comes with matplotlib and
imageio, and its default font scales: Pillow ≥ 10.1)."""
from __future__ import annotations

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from .style import TEXT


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


class Overlay:
    def __init__(self, width: int, height: int):
        self.width, self.height = width, height
        self.size = max(10, int(round(height / 32)))
        self.font = _font(self.size)
        self.line_width = max(2, int(round(height / 240)))

    def draw(self, image: np.ndarray, lines, clock: str | None, *, colour_bar=None,
             legend=None) -> np.ndarray:
        pic = Image.fromarray(image)
        d = ImageDraw.Draw(pic)
        for pts, colour in lines:
            d.line([tuple(p) for p in pts], fill=_rgb255(colour), width=self.line_width)
        pad = self.size // 2
        if clock:
            self._panel(d, d.textbbox((pad, pad), clock, font=self.font), pad)
            d.text((pad, pad), clock, fill=_rgb255(TEXT), font=self.font)
        if colour_bar is not None:
            self._colour_bar(pic, d, *colour_bar, pad)
        elif legend:
            self._legend(d, legend, pad)
        return np.asarray(pic)

    @staticmethod
    def _panel(d, bbox, margin):
        """A white card behind text, so it reads over particles and walls."""
        x0, y0, x1, y1 = bbox
        d.rectangle([x0 - margin, y0 - margin, x1 + margin, y1 + margin], fill=(255, 255, 255))

    def _colour_bar(self, pic, d, label, value_range, lut, pad):
        # the bar at least as wide as its label, so that the label stays in the picture
        label_w = int(np.ceil(d.textlength(label, font=self.font)))
        bar_w, bar_h = max(self.width // 4, 60, label_w), max(self.size // 2, 6)
        x0 = max(self.width - bar_w - 3 * pad, pad)
        y0 = pad + self.size + pad // 2
        self._panel(d, (x0 - pad, pad // 2, x0 + bar_w + pad,
                        y0 + bar_h + 2 + self.size + pad // 2), pad // 2)
        ramp = (lut[np.linspace(0, lut.shape[0] - 1, bar_w).astype(int)] * 255).astype(np.uint8)
        pic.paste(Image.fromarray(np.repeat(ramp[None], bar_h, axis=0)), (x0, y0))
        d.rectangle([x0 - 1, y0 - 1, x0 + bar_w, y0 + bar_h], outline=_rgb255(TEXT))
        d.text((x0, pad // 2), label, fill=_rgb255(TEXT), font=self.font)
        lo, hi = value_range
        for value, anchor, x in ((lo, "la", x0), (0.5 * (lo + hi), "ma", x0 + bar_w // 2),
                                 (hi, "ra", x0 + bar_w)):
            d.text((x, y0 + bar_h + 2), f"{value:.3g}", fill=_rgb255(TEXT), font=self.font,
                   anchor=anchor)

    def _legend(self, d, entries, pad):
        box = self.size
        widths = [d.textlength(name, font=self.font) for name, _ in entries]
        x0 = self.width - int(max(widths, default=0)) - box - 4 * pad
        self._panel(d, (x0, pad, x0 + box + pad // 2 + int(max(widths, default=0)),
                        pad + len(entries) * (box + pad // 2) - pad // 2), pad // 2)
        for k, (name, colour) in enumerate(entries):
            y = pad + k * (box + pad // 2)
            d.rectangle([x0, y, x0 + box, y + box], fill=_rgb255(colour))
            d.text((x0 + box + pad // 2, y), name, fill=_rgb255(TEXT), font=self.font)
