"""Finding the cameras this machine can open (`factr find-cameras`)."""

from __future__ import annotations

import glob
import os
import platform
import re
import time
from dataclasses import asdict, dataclass, field
from typing import Optional


@dataclass
class FoundCamera:
    device: object  # index or path, as the `device:` field of an opencv camera takes it
    kind: str  # "opencv" or "realsense"
    opened: bool
    width: int = 0
    height: int = 0
    fps: float = 0.0
    name: str = ""
    note: str = ""
    frame_ok: bool = False
    extra: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        return asdict(self)


def _linux_name(index: int) -> str:
    try:
        with open(f"/sys/class/video4linux/video{index}/name") as f:
            return f.read().strip()
    except OSError:
        return ""


def candidate_devices(max_index: int) -> list:
    """Device paths on Linux (/dev/video*, numeric order), else indices 0..max_index-1."""
    if platform.system() == "Linux":
        paths = glob.glob("/dev/video*")
        numbered = sorted((int(m.group(1)), p) for p in paths if (m := re.fullmatch(r"/dev/video(\d+)", p)))
        return [p for _, p in numbered]
    return list(range(max_index))


def probe_opencv(device, read_frame: bool = True) -> FoundCamera:
    import cv2

    cap = cv2.VideoCapture(device)
    found = FoundCamera(device=device, kind="opencv", opened=bool(cap.isOpened()))
    if isinstance(device, str) and (m := re.fullmatch(r"/dev/video(\d+)", device)):
        found.name = _linux_name(int(m.group(1)))
    try:
        if not found.opened:
            found.note = "could not open (in use, no permission, or a metadata-only node)"
            return found
        found.width = int(cap.get(cv2.CAP_PROP_FRAME_WIDTH))
        found.height = int(cap.get(cv2.CAP_PROP_FRAME_HEIGHT))
        found.fps = float(cap.get(cv2.CAP_PROP_FPS) or 0.0)
        if read_frame:
            deadline = time.monotonic() + 2.0
            while time.monotonic() < deadline:
                ok, image = cap.read()
                if ok and image is not None:
                    found.frame_ok = True
                    found.height, found.width = image.shape[:2]
                    break
        if found.height and found.width / found.height >= 3.0:
            found.note = "side-by-side stereo (e.g. ZED 2): use stereo_eye: left"
        elif "zed" in found.name.lower():
            found.note = "ZED camera: set capture_width/height to a stereo mode and stereo_eye: left"
    finally:
        cap.release()
    return found


def probe_realsense() -> tuple[list[FoundCamera], Optional[str]]:
    """RealSense devices, and why none could be listed (package missing, library missing) or None."""
    try:
        import pyrealsense2 as rs
    except ImportError as exc:
        return [], f"pyrealsense2 not usable: {exc}"
    found = []
    for dev in rs.context().query_devices():
        info = lambda key: dev.get_info(key) if dev.supports(key) else ""  # noqa: E731
        found.append(FoundCamera(device=info(rs.camera_info.serial_number), kind="realsense", opened=True,
                                 name=info(rs.camera_info.name)))
    return found, None


def find_cameras(max_index: int = 10, read_frames: bool = True, include_realsense: bool = True) -> dict:
    """{"cameras": [FoundCamera...], "notes": [...]} for every camera OpenCV (and pyrealsense2) can see."""
    os.environ.setdefault("OPENCV_LOG_LEVEL", "ERROR")  # OpenCV warns loudly for every node that won't open
    cameras, notes = [], []
    devices = candidate_devices(max_index)
    if not devices:
        notes.append("no /dev/video* device on this machine" if platform.system() == "Linux"
                     else "no camera index answered")
    for device in devices:
        found = probe_opencv(device, read_frames)
        if found.opened or platform.system() == "Linux":
            cameras.append(found)
    if include_realsense:
        rs_found, why = probe_realsense()
        cameras += rs_found
        if why:
            notes.append(why)
    return {"cameras": cameras, "notes": notes}
