"""The `synthetic` camera: a deterministic moving pattern at a fixed rate, with no hardware and no OpenCV."""

from __future__ import annotations

import threading
import time

import numpy as np

from factr_opencv_camera.capture import GrabbedCamera, LatestFrame
from factr_opencv_camera.config import SyntheticCameraConfig


def render(index: int, width: int, height: int, pattern: str, seed: int) -> np.ndarray:
    """Frame `index` of the pattern (RGB uint8). Pure function of its arguments."""
    image = np.zeros((height, width, 3), dtype=np.uint8)
    if pattern == "checker":
        yy, xx = np.mgrid[0:height, 0:width]
        cells = ((yy // 16 + xx // 16 + index) % 2).astype(np.uint8)
        image[...] = (cells * 255)[..., None]
    else:
        rng = np.random.default_rng(seed)
        image[...] = rng.integers(0, 64, size=3, dtype=np.uint8)  # a per-seed background colour
        image[:, index % width] = (255, 255, 255)  # the moving bar
    image[:8, :8, 0] = index % 256  # the frame index, readable by tests
    image[:8, :8, 1:] = 0
    return image


def decode_index(image: np.ndarray) -> int:
    """The index `render` wrote into a frame (mod 256)."""
    return int(image[0, 0, 0])


class SyntheticCamera(GrabbedCamera):
    type_name = "synthetic"
    Config = SyntheticCameraConfig

    def __init__(self, config: SyntheticCameraConfig):
        self.config = config
        self._grabber = None
        self._index = 0
        self._next_due = 0.0
        self._sleep = threading.Event()

    def connect(self) -> None:
        if self._grabber is not None:
            return
        self._index = 0
        self._next_due = time.monotonic()
        self._grabber = LatestFrame(self.config.name, self._grab, self.config.stale_after_s)
        self._grabber.start(first_frame_timeout_s=5.0)

    def _grab(self) -> np.ndarray:
        # Like a real sensor: the next exposure is ready one period after the previous one.
        delay = self._next_due - time.monotonic()
        if delay > 0:
            self._sleep.wait(delay)
        self._next_due = max(self._next_due + 1.0 / self.config.fps, time.monotonic() - 1.0)
        c = self.config
        image = render(self._index, c.width, c.height, c.pattern, c.seed)
        self._index += 1
        return image

    def _close_impl(self) -> None:
        self._sleep.set()
        self._stop_grabber()
