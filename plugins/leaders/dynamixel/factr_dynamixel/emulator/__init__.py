"""Device-side Dynamixel Protocol 2.0 emulator on a pseudo-terminal, for tests and benchmarks without hardware."""

from factr_dynamixel.emulator.device import DynamixelEmulator, Faults, Received, ServoSpec
from factr_dynamixel.emulator.servo import EmulatedServo, MotorParams

__all__ = ["DynamixelEmulator", "EmulatedServo", "Faults", "MotorParams", "Received", "ServoSpec"]
