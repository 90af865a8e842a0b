"""Registration is lazy (pylibfranka is not imported by `factr plugins`) and the config catches mistakes."""

import subprocess
import sys

import pydantic
import pytest

from factr_api.testing.conformance import RegistrationConformance
from factr_franka import plugin
from factr_franka.config import FrankaConfig


class TestFrankaRegistration(RegistrationConformance):
    plugin_module = plugin
    expected = {("follower", "franka")}


def test_registering_does_not_import_pylibfranka():
    code = (
        "import sys\n"
        "from factr_api.plugins import make_plugin_manager\n"
        "from factr_franka import plugin\n"
        "reg = make_plugin_manager(plugins=[plugin], autoload=False).registry\n"
        "assert reg.has('follower', 'franka')\n"
        "print('pylibfranka' in sys.modules, 'numpy' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert out[0] == "False"


def test_config_requires_an_address_and_seven_gains():
    with pytest.raises(pydantic.ValidationError, match="robot_ip"):
        FrankaConfig()
    with pytest.raises(pydantic.ValidationError, match="stiffness"):
        FrankaConfig(robot_ip="127.0.0.1", stiffness=[1, 2, 3])
    with pytest.raises(pydantic.ValidationError, match="upper_torque"):
        FrankaConfig(robot_ip="127.0.0.1", collision={"lower_torque": [50] * 7, "upper_torque": [20] * 7})
    cfg = FrankaConfig(robot_ip="127.0.0.1", gripper={"type": "franka_hand"})
    assert cfg.declared_dof() == 7 and cfg.gripper.type == "franka_hand"
    with pytest.raises(pydantic.ValidationError, match="port"):
        FrankaConfig(robot_ip="127.0.0.1", gripper={"type": "dynamixel"})
