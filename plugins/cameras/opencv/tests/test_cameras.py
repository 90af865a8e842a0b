"""The cameras: the shipped conformance suite on the synthetic camera and on the opencv camera replaying a
video file written here with OpenCV, plus shaping (ZED left eye, crop, resize) checked pixel by pixel."""

import subprocess
import sys
import threading
import time

import numpy as np
import pydantic
import pytest

from factr_api.errors import DeviceError
from factr_api.testing.conformance import CameraConformance, RegistrationConformance
from factr_opencv_camera import plugin
from factr_opencv_camera.config import OpencvCameraConfig, SyntheticCameraConfig
from factr_opencv_camera.opencv_camera import OpencvCamera
from factr_opencv_camera.synthetic import SyntheticCamera, decode_index, render

cv2 = pytest.importorskip("cv2")

W, H = 240, 60  # a small side-by-side "stereo" recording (ZED-like 4:1): left eye red, right eye blue


def write_stereo_video(path, frames=30, fps=30.0):
    """An MJPG .avi whose left half is (B,G,R) = (0, 0, 200) and right half (200, 0, 0), with a moving white
    square in the left eye. Returns the path, or None when this OpenCV build cannot write/read video."""
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), fps, (W, H))
    if not writer.isOpened():
        return None
    for i in range(frames):
        image = np.zeros((H, W, 3), np.uint8)
        image[:, : W // 2] = (0, 0, 200)
        image[:, W // 2 :] = (200, 0, 0)
        image[10:20, 5 + i : 15 + i] = 255
        writer.write(image)
    writer.release()
    cap = cv2.VideoCapture(str(path))
    ok = cap.isOpened() and cap.read()[0]
    cap.release()
    return path if ok else None


@pytest.fixture(scope="module")
def video(tmp_path_factory):
    path = write_stereo_video(tmp_path_factory.mktemp("video") / "stereo.avi")
    if path is None:
        pytest.skip("this OpenCV build cannot write and read back an MJPG video")
    return path


class TestSyntheticCameraContract(CameraConformance):
    def make(self):
        return SyntheticCamera(SyntheticCamera.Config(name="front", width=64, height=48, fps=60))


class TestVideoFileCameraContract(CameraConformance):
    @pytest.fixture(autouse=True)
    def _video(self, video):
        self.path = str(video)

    def make(self):
        return OpencvCamera(OpencvCamera.Config(name="front", device=self.path, width=W // 2, height=H, fps=30))


class TestCameraRegistration(RegistrationConformance):
    plugin_module = plugin
    expected = {("camera", "opencv"), ("camera", "synthetic"), ("camera", "realsense")}


def test_registration_does_not_import_opencv():
    code = (
        "import sys\nfrom factr_api.plugins import make_plugin_manager\nfrom factr_opencv_camera import plugin\n"
        "reg = make_plugin_manager(plugins=[plugin], autoload=False).registry\n"
        "assert reg.has('camera', 'opencv')\nprint('cv2' in sys.modules, 'pyrealsense2' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["False", "False"]


def test_zed_style_left_eye_crop_and_resize(video):
    cfg = OpencvCameraConfig(name="zed", device=str(video), stereo_eye="left", width=40, height=30, fps=30)
    with OpencvCamera(cfg) as cam:
        cam.connect()
        assert cam.is_file and cam.capture_size == (W, H)
        frame = cam.read()
    assert frame.image.shape == (30, 40, 3)
    # left eye only, resized as a whole: below the white square every pixel is the left eye's red, none of
    # the right eye's blue (MJPG is lossy: tolerances)
    below_square = frame.image[-8:].reshape(-1, 3)
    assert below_square[:, 0].min() > 150 and below_square[:, 2].max() < 60

    crop = OpencvCameraConfig(name="zed", device=str(video), stereo_eye="right",
                              crop={"x": 10, "y": 10, "width": 40, "height": 40}, width=40, height=40, fps=30)
    with OpencvCamera(crop) as cam:
        cam.connect()
        image = cam.read().image
    assert image.shape == (40, 40, 3)
    mean = image.reshape(-1, 3).mean(0)
    assert mean[2] > 150 and mean[0] < 40  # the right eye is blue


def test_crop_outside_the_frame_is_a_clear_error(video):
    cfg = OpencvCameraConfig(name="zed", device=str(video), crop={"x": 200, "y": 0, "width": 100, "height": 10},
                             width=10, height=10)
    cam = OpencvCamera(cfg)
    with pytest.raises(DeviceError, match="does not fit the 240x60 frame"):
        cam.connect()
    cam.close()
    assert not [t for t in threading.enumerate() if t.name == "camera-zed"]


def test_video_without_loop_ends_and_keeps_its_last_frame(video):
    cfg = OpencvCameraConfig(name="front", device=str(video), width=W // 2, height=H, fps=240, loop=False)
    with OpencvCamera(cfg) as cam:
        cam.connect()
        deadline = time.monotonic() + 10
        while not cam._grabber.ended and time.monotonic() < deadline:
            time.sleep(0.02)
        assert cam._grabber.ended
        assert cam.frames_captured == 30  # every frame of the file, each once
        assert cam.read().index == 29


def test_missing_device_and_unopenable_device_errors(tmp_path):
    with pytest.raises(DeviceError, match="does not exist.*find-cameras"):
        OpencvCamera(OpencvCameraConfig(device="/dev/video_factr_missing")).connect()
    junk = tmp_path / "not_a_video.avi"
    junk.write_bytes(b"this is not a video")
    with pytest.raises(DeviceError, match="could not open|no frame|stopped"):
        OpencvCamera(OpencvCameraConfig(device=str(junk), open_timeout_s=1.0)).connect()


def test_synthetic_frames_encode_their_index_and_arrive_at_the_rate():
    with SyntheticCamera(SyntheticCameraConfig(name="wrist", width=32, height=16, fps=50)) as cam:
        cam.connect()
        first = cam.read()
        time.sleep(0.3)
        later = cam.read()
    assert decode_index(first.image) == first.index % 256
    assert decode_index(later.image) == later.index % 256
    np.testing.assert_array_equal(later.image, render(later.index, 32, 16, "moving_bar", 0))
    assert later.index > first.index
    # paced like a sensor: never faster than the configured rate
    assert (later.t - first.t) / (later.index - first.index) >= 0.9 / 50


def test_stale_camera_is_reported():
    cfg = SyntheticCameraConfig(name="front", width=8, height=8, fps=0.5, stale_after_s=0.2)
    with SyntheticCamera(cfg) as cam:
        cam.connect()
        time.sleep(0.5)  # the next frame is 2 s away: the newest one is now older than stale_after_s
        with pytest.raises(DeviceError, match="stopped delivering frames"):
            cam.read()


def test_config_errors():
    with pytest.raises(pydantic.ValidationError, match="capture_width"):
        OpencvCameraConfig(capture_width=1280)
    with pytest.raises(pydantic.ValidationError):
        OpencvCameraConfig(stereo_eye="middle")
    with pytest.raises(pydantic.ValidationError):
        OpencvCameraConfig(name="Front Cam")


def test_realsense_without_a_device_is_a_clear_error():
    try:
        import pyrealsense2  # noqa: F401
    except ImportError as exc:  # e.g. libusb-1.0 missing: the camera says how to fix that instead
        from factr_opencv_camera.realsense_camera import import_rs

        with pytest.raises(DeviceError, match="pyrealsense2"):
            import_rs()
        pytest.skip(f"pyrealsense2 not importable here: {exc}")
    from factr_opencv_camera.config import RealsenseCameraConfig
    from factr_opencv_camera.realsense_camera import RealsenseCamera

    import pyrealsense2 as rs

    if len(rs.context().query_devices()):
        pytest.skip("a RealSense is connected to this machine")
    with pytest.raises(DeviceError, match="no RealSense device is connected"):
        RealsenseCamera(RealsenseCameraConfig(name="wrist")).connect()
