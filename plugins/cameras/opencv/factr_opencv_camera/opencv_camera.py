"""The `opencv` camera: a UVC device (webcam, ZED 2 in UVC mode) or a video file, via cv2.VideoCapture."""

from __future__ import annotations

import os
import time

import numpy as np

from factr_api.errors import DeviceError
from factr_opencv_camera.capture import EndOfStream, GrabbedCamera, LatestFrame
from factr_opencv_camera.config import OpencvCameraConfig
from factr_opencv_camera.shaping import shape_frame


def import_cv2():
    try:
        import cv2
    except ImportError:
        raise DeviceError("the opencv camera needs OpenCV. Fix: pip install opencv-python-headless") from None
    return cv2


_BACKENDS = {"auto": "CAP_ANY", "v4l2": "CAP_V4L2", "ffmpeg": "CAP_FFMPEG", "gstreamer": "CAP_GSTREAMER"}


class OpencvCamera(GrabbedCamera):
    type_name = "opencv"
    Config = OpencvCameraConfig

    def __init__(self, config: OpencvCameraConfig):
        self.config = config
        self._cap = None
        self._grabber = None
        self._is_file = isinstance(config.device, str) and os.path.isfile(config.device)
        self._next_due = 0.0
        self.capture_size: tuple[int, int] | None = None  # what the device actually delivers (w, h)
        self.device_fps: float | None = None

    @property
    def is_file(self) -> bool:
        return self._is_file

    def connect(self) -> None:
        if self._grabber is not None:
            return
        cv2 = import_cv2()
        c = self.config
        if isinstance(c.device, str) and not self._is_file and not os.path.exists(c.device) and "://" not in c.device:
            raise DeviceError(f"camera '{c.name}': {c.device} does not exist. Run `factr find-cameras` to list "
                              "the cameras this machine sees")
        cap = cv2.VideoCapture(c.device, getattr(cv2, _BACKENDS[c.backend]))
        if not cap.isOpened():
            cap.release()
            raise DeviceError(
                f"camera '{c.name}': OpenCV could not open {c.device!r}. Check it is plugged in and not used by "
                "another program; `factr find-cameras` lists what opens (on Linux, your user needs the 'video' "
                "group)")
        if not self._is_file:
            if c.fourcc:
                cap.set(cv2.CAP_PROP_FOURCC, cv2.VideoWriter_fourcc(*c.fourcc))
            if c.capture_width:
                cap.set(cv2.CAP_PROP_FRAME_WIDTH, c.capture_width)
                cap.set(cv2.CAP_PROP_FRAME_HEIGHT, c.capture_height)
            cap.set(cv2.CAP_PROP_FPS, c.fps)
            cap.set(cv2.CAP_PROP_BUFFERSIZE, 1)  # keep the driver queue short: we want the newest exposure
        self._cap = cap
        self.capture_size = (int(cap.get(cv2.CAP_PROP_FRAME_WIDTH)), int(cap.get(cv2.CAP_PROP_FRAME_HEIGHT)))
        self.device_fps = float(cap.get(cv2.CAP_PROP_FPS)) or None
        if c.capture_width and not self._is_file and self.capture_size != (c.capture_width, c.capture_height):
            w, h = self.capture_size
            cap.release()
            self._cap = None
            raise DeviceError(
                f"camera '{c.name}' does not support {c.capture_width}x{c.capture_height}; it delivers {w}x{h}. "
                "Use a resolution the device lists (`factr find-cameras`), or leave capture_width/height unset")
        self._next_due = time.monotonic()
        self._grabber = LatestFrame(c.name, self._grab, c.stale_after_s)
        try:
            self._grabber.start(c.open_timeout_s)
        except BaseException:
            self._release()
            raise

    def _grab(self) -> np.ndarray:
        cv2 = import_cv2()
        if self._is_file:
            # A file decodes as fast as the CPU allows; pace it like the camera that recorded it.
            delay = self._next_due - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            self._next_due = max(self._next_due + 1.0 / self.config.fps, time.monotonic() - 1.0)
        ok, image = self._cap.read()
        if not ok and self._is_file:
            if not self.config.loop:
                raise EndOfStream()
            self._cap.set(cv2.CAP_PROP_POS_FRAMES, 0)
            ok, image = self._cap.read()
        if not ok or image is None:
            raise DeviceError(f"camera '{self.config.name}' stopped delivering frames (unplugged?)")
        return shape_frame(image, self.config)

    @property
    def frames_captured(self) -> int:
        return self._grabber.frames_captured if self._grabber is not None else 0

    def _release(self) -> None:
        self._stop_grabber()
        if self._cap is not None:
            self._cap.release()
            self._cap = None

    def _close_impl(self) -> None:
        self._release()
