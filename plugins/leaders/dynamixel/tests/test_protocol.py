"""Protocol 2.0 framing of the emulator, checked against the e-Manual's example packet and the SDK's own codec."""

import random

from dynamixel_sdk import PacketHandler

from factr_dynamixel import protocol as proto

SDK = PacketHandler(2.0)


def test_ping_packet_matches_the_manual_example():
    # e-Manual, Protocol 2.0, "Ping" example: ID 1 -> FF FF FD 00 01 03 00 01 19 4E
    assert proto.instruction_packet(1, proto.INST_PING) == bytes.fromhex("FFFFFD00010300011 94E".replace(" ", ""))


def test_crc_agrees_with_the_sdk_on_random_data():
    rng = random.Random(0)
    for _ in range(200):
        data = bytes(rng.randrange(256) for _ in range(rng.randrange(1, 80)))
        assert proto.crc16(data) == SDK.updateCRC(0, list(data), len(data))


def test_byte_stuffing_round_trip_and_matches_sdk():
    params = bytes([0x74, 0x00, 0xFF, 0xFF, 0xFD, 0x01, 0xFF, 0xFF, 0xFD])
    packet = proto.instruction_packet(3, proto.INST_WRITE, params)
    # two FF FF FD sequences -> two stuffing bytes; LEN = 1 (inst) + 9 params + 2 stuffing + 2 CRC
    assert packet[5] | (packet[6] << 8) == 14
    # the SDK builds the same bytes
    tx = [0] * 7 + [proto.INST_WRITE] + list(params) + [0, 0]
    tx[4], tx[5], tx[6] = 3, len(params) + 3, 0
    stuffed = SDK.addStuffing(tx)
    total = (stuffed[5] | stuffed[6] << 8) + 7
    stuffed[0:4] = [0xFF, 0xFF, 0xFD, 0x00]
    crc = SDK.updateCRC(0, stuffed, total - 2)
    stuffed[total - 2], stuffed[total - 1] = crc & 0xFF, crc >> 8
    assert bytes(stuffed[:total]) == packet
    decoded = proto.decode(packet)
    assert decoded.params == params and decoded.instruction == proto.INST_WRITE


def test_parser_resynchronises_and_reports_bad_crc():
    good = proto.instruction_packet(5, proto.INST_READ, bytes([132, 0, 4, 0]))
    bad = bytearray(proto.instruction_packet(6, proto.INST_PING))
    bad[-1] ^= 0x55
    stream = b"\x00\x13garbage" + good[:5] + good[5:] + bytes(bad) + b"\xff\xff"
    parser = proto.PacketParser()
    out = []
    for i in range(0, len(stream), 3):  # arrives in small pieces, as from a UART
        out.extend(parser.feed(stream[i:i + 3]))
    assert isinstance(out[0], proto.Packet) and out[0].dxl_id == 5 and out[0].params == bytes([132, 0, 4, 0])
    assert isinstance(out[1], proto.BadPacket) and out[1].dxl_id == 6
    assert len(out) == 2


def test_emulator_survives_malformed_instructions():
    import os
    import select

    from factr_dynamixel.emulator import DynamixelEmulator

    with DynamixelEmulator([(1, "XC330-T288-T")], realtime=False) as emu:
        fd = os.open(emu.port, os.O_RDWR | os.O_NOCTTY)
        try:
            os.write(fd, proto.instruction_packet(0xFE, proto.INST_SYNC_WRITE, b"\x66"))  # truncated params
            os.write(fd, proto.instruction_packet(1, 0x77))  # unknown instruction -> Instruction Error status
            os.write(fd, proto.instruction_packet(1, proto.INST_PING))
            got = b""
            while len(got) < 11 + 14 and select.select([fd], [], [], 2.0)[0]:
                got += os.read(fd, 100)
        finally:
            os.close(fd)
        packets = list(proto.PacketParser().feed(got))
        assert [p.params[0] for p in packets] == [proto.ERR_INSTRUCTION, 0]  # error byte of each status
        assert packets[1].params[1:3] == bytes([1220 & 0xFF, 1220 >> 8])
        assert emu.errors == []
