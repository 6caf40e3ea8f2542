"""Writing pictures into an MP4 (H.264 through imageio-ffmpeg's own ffmpeg) and, on request, a
GIF (Pillow), frame by frame: a run that fails keeps a playable video of what came before."""
from __future__ import annotations

from pathlib import Path

import numpy as np


class VideoError(RuntimeError):
    pass


class VideoWriter:
    def __init__(self, path: str | Path, fps: float, *, gif_path: str | Path | None = None,
                 gif_width: int = 480):
        import imageio.v2 as imageio
        try:
            import imageio_ffmpeg  # noqa: F401 - the MP4 encoder's binary
        except ImportError as err:
            raise VideoError("an MP4 needs imageio-ffmpeg: pip install 'taichi-sph[video]' "
                             "(scripts/setup.sh installs it)") from err
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.fps = fps
        # macro_block_size 2: even sizes are enough for yuv420p, no resizing.
        self._mp4 = imageio.get_writer(self.path, fps=fps, codec="libx264", quality=7,
                                       pixelformat="yuv420p", macro_block_size=2,
                                       ffmpeg_log_level="error")
        self.gif_path = Path(gif_path) if gif_path else None
        self.gif_width = gif_width
        self._gif_frames: list = []
        self.frames = 0

    @classmethod
    def for_render(cls, path: str | Path, opts) -> "VideoWriter":
        """The writer a ``[render]`` table asks for: its fps, and a GIF beside the MP4 if
        ``opts.gif``."""
        path = Path(path)
        return cls(path, opts.fps, gif_path=path.with_suffix(".gif") if opts.gif else None,
                   gif_width=opts.gif_width)

    def append(self, image: np.ndarray) -> None:
        self._mp4.append_data(image)
        if self.gif_path is not None:
            from PIL import Image
            pic = Image.fromarray(image)
            h = max(2, int(round(pic.height * self.gif_width / pic.width)))
            self._gif_frames.append(pic.resize((self.gif_width, h), Image.LANCZOS)
                                    .quantize(colors=128))
        self.frames += 1

    def close(self) -> None:
        if self._mp4 is not None:
            self._mp4.close()
            self._mp4 = None
        if self.gif_path is not None and self._gif_frames:
            first, *rest = self._gif_frames
            first.save(self.gif_path, save_all=True, append_images=rest,
                       duration=int(round(1000 / self.fps)), loop=0, optimize=False)
            self._gif_frames = []
