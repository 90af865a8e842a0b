import pytest

from factr_dynamixel.emulator import DynamixelEmulator
from factr_dynamixel.testing import factr_specs


@pytest.fixture
def emulator():
    emu = DynamixelEmulator(factr_specs(), realtime=False).start()
    yield emu
    emu.stop()
