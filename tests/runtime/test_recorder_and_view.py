"""The wall-clock recorder keeps camera reads and disk writes off the haptic thread; the live view renders."""

from __future__ import annotations

import threading

import numpy as np
from rich.console import Console

from doubles import toy_rig
from factr_api.config.sections.teleop import TeleopConfig
from factr_api.data import DatasetReader, DatasetWriter
from factr_api.interfaces import Camera
from factr_api.runtime.frames import frame_features
from factr_api.runtime.live import LiveView
from factr_api.runtime.recorder import ThreadedRecorder
from factr_api.runtime.session import TeleopSession
from factr_api.types import Frame


class ThreadNotingCamera(Camera):
    type_name = "thread_noting"

    def __init__(self):
        self.threads = set()
        self.index = 0

    name, height, width = "front", 16, 20

    def read(self):
        self.threads.add(threading.get_ident())
        self.index += 1
        return Frame(t=0.0, image=np.full((16, 20, 3), self.index % 255, np.uint8), camera="front", index=self.index)


def test_threaded_recorder_reads_cameras_and_writes_off_the_haptic_thread(tmp_path):
    rig = toy_rig()
    cam = ThreadNotingCamera()
    rig.cameras = [cam]
    session = TeleopSession(rig, TeleopConfig(rate_hz=200, clock="wall", live=False))
    assert not session.clock.simulated
    writer = DatasetWriter(tmp_path / "ds", frame_features(rig), fps=30)
    recorder = ThreadedRecorder(writer, rig, 30)
    session.observers.append(recorder)
    session.connect()
    session.start()
    recorder.begin()
    session.run(0.4)
    pending = recorder.end(keep=True, success=True)
    assert pending.wait(10) and pending.result == 0
    recorder.close()
    assert cam.threads and threading.get_ident() not in cam.threads
    ds = DatasetReader(tmp_path / "ds")
    assert ds.num_episodes == 1 and ds.episodes[0]["length"] >= 3
    images = ds.episode(0)["observation.images.front"]
    assert len(np.unique(images[:, 0, 0, 0])) == len(images)  # a fresh camera frame each time, in order


def test_live_view_shows_rate_modes_and_trips():
    rig = toy_rig()
    session = TeleopSession(rig, TeleopConfig(rate_hz=500, live=False))
    session.connect()
    session.start()
    session.run(0.2)
    session.trips.trip(0.1, "arm", "estop", "test trip")
    console = Console(record=True, width=120)
    console.print(LiveView(session, status=lambda: "episode 1 of 3"))
    text = console.export_text()
    for needle in ("sim (lockstep)", "deadline misses", "arm arm", "streaming", "estop", "test trip", "episode 1 of 3"):
        assert needle in text
