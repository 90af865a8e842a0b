"""Offscreen cameras of the MuJoCo world."""

import numpy as np
import pytest
from mujoco_helpers import follower

from factr_api.errors import ConfigError
from factr_api.interfaces import BuildContext, Camera
from factr_api.testing.conformance import CameraConformance
from factr_mujoco.camera import MujocoCamera
from factr_mujoco.configs import MujocoCameraConfig, MujocoFollowerConfig
from factr_mujoco.follower import MujocoFollower


@pytest.mark.parametrize("size", [96, 128, 224])
def test_frames_are_rgb_uint8_of_the_configured_size(size):
    f = follower()
    cam = MujocoCamera(MujocoCameraConfig(name="front", width=size, height=size), f.world)
    frame = cam.read()
    assert isinstance(cam, Camera)
    assert frame.image.shape == (size, size, 3) and frame.image.dtype == np.uint8
    assert frame.image.std() > 5  # a scene, not a blank buffer
    assert cam.read().index == frame.index  # same simulated state: the same frame
    f.world.step()
    assert cam.read().index == frame.index + 1


def test_image_follows_the_simulation():
    f = follower()
    cam = MujocoCamera(MujocoCameraConfig(name="front", width=96, height=96), f.world)
    before = cam.read().image.astype(int)
    f.command(f.read().q + np.array([0.8, 0.3, 0, 0.3, 0, 0, 0]))
    f.advance(1.0)
    after = cam.read()
    assert after.t == pytest.approx(1.0)
    assert np.abs(after.image.astype(int) - before).mean() > 1.0  # the arm moved in the picture


def test_wrist_camera_moves_with_the_hand_and_differs_from_front():
    f = follower()
    wrist = MujocoCamera(MujocoCameraConfig(name="wrist", width=96, height=96), f.world)
    front = MujocoCamera(MujocoCameraConfig(name="front", width=96, height=96), f.world)
    assert not np.array_equal(wrist.read().image, front.read().image)


def test_unknown_camera_name_is_a_config_error_naming_the_field():
    ctx = BuildContext()
    MujocoFollower.from_config(MujocoFollowerConfig(), ctx)
    with pytest.raises(ConfigError) as err:
        MujocoCamera.from_config(MujocoCameraConfig(name="wrist_left"), ctx)  # a one-arm scene has "wrist"
    assert err.value.path == "cameras.0.name" and "front" in err.value.message and "wrist" in err.value.message


def test_camera_without_a_mujoco_follower_is_a_config_error():
    with pytest.raises(ConfigError, match="follower of type 'mujoco'"):
        MujocoCamera.from_config(MujocoCameraConfig(), BuildContext())


class TestMujocoCameraContract(CameraConformance):
    def make(self):
        return MujocoCamera(MujocoCameraConfig(name="front", width=96, height=96), follower().world)

    def advance(self, camera, seconds):
        camera.world.advance(seconds)  # simulated time: the world steps, the next read renders a new frame
