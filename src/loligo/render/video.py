"""Frames to a file: ``.png`` (the last frame), ``.gif`` (Pillow) or ``.mp4`` (H.264 through the ffmpeg that the
imageio-ffmpeg wheel ships). Written to a temporary file beside the target and renamed when complete, so an
interrupted run leaves nothing half-written."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from loligo.errors import LoligoError

SUFFIXES = (".png", ".gif", ".mp4")


def parse_size(text: str) -> tuple[int, int]:
    """``"1280x720"`` -> ``(1280, 720)``; a :class:`LoligoError` unless both are whole numbers 16 .. 8192."""
    width, sep, height = text.lower().partition("x")
    if not (sep and width.isdigit() and height.isdigit() and 16 <= int(width) <= 8192 and 16 <= int(height) <= 8192):
        raise LoligoError(f"--size {text!r}: expected WIDTHxHEIGHT in pixels, each 16 to 8192 (e.g. 1280x720)")
    return int(width), int(height)


def check_output(path: Path, size: tuple[int, int]) -> None:
    """Raise :class:`LoligoError` before any work if ``path`` cannot take frames of ``size``."""
    if path.suffix.lower() not in SUFFIXES:
        raise LoligoError(f"{path}: cannot write frames there: expected a {', '.join(SUFFIXES)} file")
    if not path.resolve().parent.is_dir():
        raise LoligoError(f"{path}: cannot write: the folder does not exist")
    if path.suffix.lower() == ".mp4" and (size[0] % 2 or size[1] % 2):
        raise LoligoError(f"{path}: H.264 needs an even width and height, not {size[0]}x{size[1]}")


class FrameWriter:
    """Collects ``(height, width, 3)`` uint8 frames for ``path`` at ``fps`` frames per second; :meth:`close`
    completes the file (use as a context manager: an exception discards it)."""

    def __init__(self, path: str | os.PathLike[str], size: tuple[int, int], fps: float = 30.0) -> None:
        self.path = Path(path)
        check_output(self.path, size)
        self.size, self.fps = size, fps
        self.kind = self.path.suffix.lower()
        self.partial = self.path.with_name(f".{self.path.stem}.part{self.path.suffix}")
        self.frames = 0
        self._last: np.ndarray | None = None
        self._gif: list = []
        self._ffmpeg = None
        if self.kind == ".mp4":
            import imageio_ffmpeg

            self._ffmpeg = imageio_ffmpeg.write_frames(
                str(self.partial),
                size,
                fps=fps,
                codec="libx264",
                quality=7,
                macro_block_size=2,
                ffmpeg_log_level="error",
            )
            self._ffmpeg.send(None)  # starts ffmpeg

    def __enter__(self) -> FrameWriter:
        return self

    def __exit__(self, kind: object, *exc: object) -> None:
        if kind is None:
            self.close()
        else:
            self.discard()

    def write(self, frame: np.ndarray) -> None:
        if frame.shape != (self.size[1], self.size[0], 3):
            raise ValueError(f"frame of shape {frame.shape}, expected {(self.size[1], self.size[0], 3)}")
        self.frames += 1
        if self.kind == ".png":
            self._last = frame
        elif self.kind == ".gif":
            from PIL import Image

            self._gif.append(Image.fromarray(frame).quantize(colors=128, method=Image.Quantize.MEDIANCUT))
        else:
            self._ffmpeg.send(np.ascontiguousarray(frame))

    def close(self) -> Path:
        """Finish the file and move it into place; returns its path."""
        from PIL import Image

        if not self.frames:
            self.discard()
            raise LoligoError(f"{self.path}: no frame was rendered")
        if self.kind == ".png":
            Image.fromarray(self._last).save(self.partial, format="PNG")
        elif self.kind == ".gif":
            first, *rest = self._gif
            first.save(self.partial, format="GIF", save_all=True, append_images=rest, loop=0,
                       duration=round(1000 / self.fps), optimize=True)  # fmt: skip
        else:
            self._ffmpeg.close()
        os.replace(self.partial, self.path)
        return self.path

    def discard(self) -> None:
        if self._ffmpeg is not None:
            self._ffmpeg.close()
            self._ffmpeg = None
        self.partial.unlink(missing_ok=True)
