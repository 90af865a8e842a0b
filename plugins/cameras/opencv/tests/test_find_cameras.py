"""`factr find-cameras`: lists what opens, explains what is missing, exits 2 when nothing opens."""

import json
import sys

import pytest

from factr_api.cli.app import main

cv2 = pytest.importorskip("cv2")


def test_json_listing_runs_on_a_machine_without_cameras(capsys, monkeypatch):
    from factr_opencv_camera import discovery

    monkeypatch.setattr(discovery, "candidate_devices", lambda max_index: [])
    assert main(["find-cameras", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["cameras"] == []
    assert any("no /dev/video" in n or "no camera" in n for n in out["notes"])


def test_text_listing_fails_clearly_when_nothing_opens(capsys, monkeypatch):
    from factr_opencv_camera import discovery

    monkeypatch.setattr(discovery, "candidate_devices", lambda max_index: ["/dev/video_factr_missing"])
    assert main(["find-cameras", "--no-frames"]) == 2
    captured = capsys.readouterr()
    assert "/dev/video_factr_missing" in captured.out and "could not open" in captured.out
    assert "no camera could be opened" in captured.err


def test_probe_reports_size_and_flags_side_by_side_stereo(tmp_path):
    from factr_opencv_camera.discovery import probe_opencv

    import numpy as np

    path = tmp_path / "zed.avi"
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 30.0, (256, 64))
    if not writer.isOpened():
        pytest.skip("this OpenCV build cannot write video")
    for _ in range(3):
        writer.write(np.full((64, 256, 3), 90, np.uint8))
    writer.release()
    found = probe_opencv(str(path))
    assert found.opened and found.frame_ok
    assert (found.width, found.height) == (256, 64)
    assert "stereo_eye: left" in found.note


def test_missing_plugin_is_explained(capsys, monkeypatch):
    import factr_opencv_camera

    monkeypatch.delattr(factr_opencv_camera, "discovery", raising=False)
    monkeypatch.setitem(sys.modules, "factr_opencv_camera.discovery", None)  # as if not installed
    assert main(["find-cameras"]) == 2
    assert "pip install factr-opencv-camera" in capsys.readouterr().err


def test_missing_opencv_is_explained(capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "cv2", None)  # as if opencv-python-headless were not installed
    assert main(["find-cameras"]) == 2
    assert "pip install opencv-python-headless" in capsys.readouterr().err
