"""DynamixelBus (dynamixel-sdk over pyserial) against the device emulator: the bytes on the wire, retries,
faults, and the servo features the leader depends on."""

import math

import pytest

from factr_api.errors import DeviceError
from factr_dynamixel import control_table as ct
from factr_dynamixel import protocol as proto
from factr_dynamixel.bus import BusLost, DynamixelBus
from factr_dynamixel.emulator import DynamixelEmulator

from factr_dynamixel.testing import EMULATOR_TIMEOUT_MS as TIMEOUT_MS


@pytest.fixture
def pair():
    emu = DynamixelEmulator([(1, "XC330-T288-T", 1.0), (2, "XM430-W210-T", 2.0), (3, "XM430-W350-T", 3.0)],
                            realtime=False).start()
    bus = DynamixelBus(emu.port, packet_timeout_ms=TIMEOUT_MS, retries=3).open()
    yield emu, bus
    bus.close()
    emu.stop()


def test_ping_reads_model_numbers_and_verify_names_every_mismatch(pair):
    emu, bus = pair
    assert [bus.ping(i) for i in (1, 2, 3)] == [1220, 1030, 1020]
    bus.verify({1: "XC330-T288-T", 2: "XM430-W210-T", 3: "XM430-W350-T"})
    with pytest.raises(DeviceError) as err:
        bus.verify({1: "XM430-W210-T", 2: "XM430-W210-T", 9: "XC330-T288-T"})
    text = str(err.value)
    assert "ID 1 is a XC330-T288-T, expected XM430-W210-T" in text and "ID 9 (XC330-T288-T) does not answer" in text


def test_sync_write_sends_exactly_the_protocol_bytes(pair):
    emu, bus = pair
    bus.sync_write([1, 2, 3], ct.GOAL_CURRENT, 2, [300, -2, 0])
    bus.ping(1)  # a round trip guarantees the emulator has processed the sync write
    sent = emu.instructions(proto.INST_SYNC_WRITE)[-1]
    params = bytes([102, 0, 2, 0, 1, 0x2C, 0x01, 2, 0xFE, 0xFF, 3, 0x00, 0x00])
    body = bytes([0xFF, 0xFF, 0xFD, 0x00, 0xFE, len(params) + 3, 0, 0x83]) + params
    crc = proto.crc16(body)
    assert sent.raw == body + bytes([crc & 0xFF, crc >> 8])
    assert [emu.servo(i).goal_current_raw for i in (1, 2, 3)] == [300, -2, 0]


def test_sync_read_returns_the_servo_state(pair):
    emu, bus = pair
    emu.servo(2).q = -7.5  # multi-turn, negative
    emu.servo(3).dq = 1.2
    state = bus.read_state([1, 2, 3])
    req = emu.instructions(proto.INST_SYNC_READ)[-1]
    assert req.dxl_id == proto.BROADCAST_ID and req.params == bytes([126, 0, 10, 0, 1, 2, 3])
    assert state.position.tolist() == [round(1.0 / ct.RAD_PER_PULSE), round(-7.5 / ct.RAD_PER_PULSE),
                                       round(3.0 / ct.RAD_PER_PULSE)]
    assert state.velocity[2] == round(1.2 / ct.RAD_S_PER_VELOCITY_UNIT)


def test_lost_and_corrupt_answers_are_retried_within_bound(pair):
    emu, fast_bus = pair
    fast_bus.close()
    # a long timeout, so that on a loaded machine only the injected faults cause retries (exact counts below)
    bus = DynamixelBus(emu.port, packet_timeout_ms=150, retries=3).open()
    emu.faults.drop_responses = 2  # both lost within one sync read: one retry
    assert bus.read_state([1, 2, 3]).position.shape == (3,)
    assert bus.retry_count == 1
    emu.faults.corrupt_responses = 1
    bus.read_state([1, 2, 3])
    assert bus.retry_count == 2
    emu.faults.drop_instructions = 1  # the request itself is lost
    assert bus.ping(2) == 1030
    assert bus.retry_count == 3
    before = len(emu.instructions(proto.INST_SYNC_READ))
    emu.faults.mute = True  # no answer at all: a clear failure after the bound, not an endless loop
    with pytest.raises(BusLost, match="after 4 tries"):
        bus.read_state([1, 2, 3])
    assert len(emu.instructions(proto.INST_SYNC_READ)) - before == 4


def test_slow_answer_is_a_timeout_then_a_retry(pair):
    emu, bus = pair
    emu.faults.response_delay_s = 1.5 * TIMEOUT_MS / 1000  # later than the timeout: the first try gives up
    assert bus.ping(1) == 1220
    assert bus.retry_count >= 1
    emu.faults.response_delay_s = 0.0


def test_write_errors_are_reported_with_the_register(pair):
    emu, bus = pair
    bus.write(1, ct.OPERATING_MODE, 1, ct.MODE_CURRENT)
    bus.set_torque([1], True)
    with pytest.raises(DeviceError, match=r"operating mode \(11\).*access error"):
        bus.write(1, ct.OPERATING_MODE, 1, ct.MODE_POSITION)  # EEPROM is locked with torque on


def test_hardware_error_raises_the_alert_bit_in_a_sync_read(pair):
    emu, bus = pair
    assert bus.hardware_errors([1, 2, 3]) == {}
    emu.servo(2).hardware_error = 0x20
    bus.read_state([1, 2, 3])
    assert bus.alerts == {2}
    assert bus.hardware_errors([1, 2, 3]) == {2: 0x20}
    assert ct.describe_hardware_error(0x24) == "overheating, overload (sustained load above the rating)"


def test_current_mode_moves_the_shaft_the_commanded_way(pair):
    emu, bus = pair
    bus.write(2, ct.OPERATING_MODE, 1, ct.MODE_CURRENT)
    bus.set_torque([2], True)
    q0 = bus.read_state([2]).position[0]
    bus.sync_write([2], ct.GOAL_CURRENT, 2, [-200])  # -0.538 A -> -0.70 N·m on an XM430-W210
    bus.ping(2)
    emu.advance(0.2)
    state = bus.read_state([2])
    assert state.current[0] == -200
    assert state.position[0] < q0 - 100 and state.velocity[0] < 0
    # motor model: J ddq = kt I - b dq  ->  terminal speed kt*I/b
    servo = emu.servo(2)
    assert math.isclose(servo.model.torque_constant, 3.0 / 2.3)


def test_watchdog_makes_servos_limp_when_the_host_goes_quiet(pair):
    emu, bus = pair
    bus.write(1, ct.OPERATING_MODE, 1, ct.MODE_CURRENT)
    bus.set_watchdog([1], 100)
    assert bus.read(1, ct.BUS_WATCHDOG, 1) == 5
    bus.set_torque([1], True)
    bus.sync_write([1], ct.GOAL_CURRENT, 2, [400])
    bus.ping(1)
    emu.advance(0.05)
    assert emu.servo(1).commanded_current() > 0.39
    emu.advance(0.2)  # 250 ms without a packet > 100 ms
    assert emu.servo(1).watchdog_tripped and emu.servo(1).commanded_current() == 0.0
    assert bus.read(1, ct.BUS_WATCHDOG, 1) == 0xFF
    with pytest.raises(DeviceError, match="access error"):
        bus.write(1, ct.GOAL_CURRENT, 2, 10)  # goals are locked until the error is cleared
    bus.set_watchdog([1], 100)  # writes 0 first, which clears the error
    assert not emu.servo(1).watchdog_tripped


def test_broadcast_torque_off_reaches_servos_whose_answers_are_lost(pair):
    emu, bus = pair
    bus.set_torque([1, 2, 3], True)
    emu.faults.mute = True
    assert bus.torque_off_everywhere()
    emu.faults.mute = False
    bus.ping(1)
    assert not any(emu.servo(i).torque_enabled for i in (1, 2, 3))


def test_unplugged_adapter_is_a_bus_lost_error(pair):
    emu, bus = pair
    emu.disconnect()
    with pytest.raises(BusLost):
        for _ in range(3):
            bus.read_state([1, 2, 3])
    assert bus.torque_off_everywhere() in (True, False)  # never raises


def test_port_that_does_not_exist_or_is_busy(pair, tmp_path):
    emu, bus = pair
    with pytest.raises(DeviceError, match="does not exist"):
        DynamixelBus(str(tmp_path / "ttyUSB7")).open()
    with pytest.raises(DeviceError, match="is busy"):
        DynamixelBus(emu.port).open()
    with pytest.raises(DeviceError, match="baud rate"):
        DynamixelBus(emu.port, baudrate=12345)


def test_broadcast_ping_finds_every_servo(pair):
    emu, bus = pair
    assert bus.broadcast_ping() == {1: 1220, 2: 1030, 3: 1020}


def test_latency_timer_check_gives_the_fix(tmp_path, monkeypatch):
    from factr_dynamixel import latency

    dev = tmp_path / "bus" / "usb-serial" / "devices" / "ttyUSB0"
    dev.mkdir(parents=True)
    (dev / "latency_timer").write_text("16\n")
    monkeypatch.setenv("FACTR_SYSFS_ROOT", str(tmp_path))
    assert latency.read_latency_timer("/dev/ttyUSB0") == 16
    advice = latency.latency_advice("/dev/ttyUSB0")
    assert "16 ms" in advice and f"echo 1 | sudo tee {dev / 'latency_timer'}" in advice
    (dev / "latency_timer").write_text("1\n")
    assert latency.latency_advice("/dev/ttyUSB0") is None
    assert latency.read_latency_timer("/dev/pts/3") is None


def test_gripper_style_use_current_based_position_and_present_current(pair):
    """What a follower's XM430-W350-T gripper does: current-based position mode, squeeze an object, read the
    current as the grasp-force proxy."""
    emu, bus = pair
    bus.write(3, ct.OPERATING_MODE, 1, ct.MODE_CURRENT_BASED_POSITION)
    bus.write(3, ct.GOAL_CURRENT, 2, 150)  # caps the squeeze at 150 x 2.69 mA
    bus.set_torque([3], True)
    bus.write(3, ct.GOAL_POSITION, 4, round(5.0 / ct.RAD_PER_PULSE))  # closing, 2 rad away
    # an object at 3.2 rad, stiff as a 50 N·m/rad spring
    emu.external_torque = lambda t, servos: {3: -50.0 * max(0.0, servos[3].q - 3.2)}
    emu.advance(1.0)  # contact rings (lightly damped), then settles
    assert bus.read_current_a(3, "XM430-W350-T") == pytest.approx(150 * 0.00269, rel=1e-6)
    squeeze = 150 * 0.00269 * 4.1 / 2.3  # N·m at the capped current
    q = bus.read(3, ct.PRESENT_POSITION, 4, signed=True) * ct.RAD_PER_PULSE
    assert q == pytest.approx(3.2 + squeeze / 50.0, abs=2 * ct.RAD_PER_PULSE)  # held at the object, short of the goal


def test_changing_a_servo_id_moves_it_on_the_bus(pair):
    emu, bus = pair
    bus.write(1, ct.ID, 1, 7)
    assert bus.ping(7) == 1220
    with pytest.raises(BusLost):
        bus.ping(1)
