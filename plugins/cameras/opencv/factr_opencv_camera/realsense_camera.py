"""The `realsense` camera: the colour stream of an Intel RealSense through pyrealsense2."""

from __future__ import annotations

import numpy as np

from factr_api.errors import DeviceError
from factr_opencv_camera.capture import GrabbedCamera, LatestFrame
from factr_opencv_camera.config import RealsenseCameraConfig


def import_rs():
    try:
        import pyrealsense2 as rs
    except ImportError as exc:
        hint = ("the system library libusb-1.0 is missing. Fix: sudo apt-get install libusb-1.0-0"
                if "libusb" in str(exc) else "Fix: pip install pyrealsense2")
        raise DeviceError(f"the realsense camera needs pyrealsense2 ({exc}); {hint}") from None
    return rs


class RealsenseCamera(GrabbedCamera):
    type_name = "realsense"
    Config = RealsenseCameraConfig

    def __init__(self, config: RealsenseCameraConfig):
        self.config = config
        self._pipeline = None
        self._grabber = None

    def connect(self) -> None:
        if self._grabber is not None:
            return
        rs = import_rs()
        c = self.config
        devices = list(rs.context().query_devices())
        if not devices:
            raise DeviceError(f"camera '{c.name}': no RealSense device is connected (check the USB 3 cable)")
        serials = [d.get_info(rs.camera_info.serial_number) for d in devices]
        if c.serial is not None and c.serial not in serials:
            raise DeviceError(f"camera '{c.name}': no RealSense with serial {c.serial}; connected: {serials}")
        rs_config = rs.config()
        if c.serial is not None:
            rs_config.enable_device(c.serial)
        rs_config.enable_stream(rs.stream.color, c.capture_width, c.capture_height, rs.format.rgb8, int(c.fps))
        pipeline = rs.pipeline()
        try:
            pipeline.start(rs_config)
        except RuntimeError as exc:
            raise DeviceError(f"camera '{c.name}': the RealSense refused {c.capture_width}x{c.capture_height} at "
                              f"{c.fps:g} fps: {exc}") from None
        self._pipeline = pipeline
        self._grabber = LatestFrame(c.name, self._grab, c.stale_after_s)
        self._grabber.start(first_frame_timeout_s=5.0)

    def _grab(self) -> np.ndarray:
        from factr_opencv_camera.shaping import shape_frame

        frames = self._pipeline.wait_for_frames(2000)
        color = frames.get_color_frame()
        if not color:
            raise DeviceError(f"camera '{self.config.name}': the RealSense delivered no colour frame")
        return shape_frame(np.asanyarray(color.get_data()), self.config, bgr=False)

    def _close_impl(self) -> None:
        self._stop_grabber()
        if self._pipeline is not None:
            try:
                self._pipeline.stop()
            except RuntimeError:
                pass
            self._pipeline = None
