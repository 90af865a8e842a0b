"""factr-dynamixel: the FACTR leader arm on Dynamixel servos (Protocol 2.0), its reusable bus and a device
emulator. Importing this package is cheap: dynamixel-sdk is imported by `factr_dynamixel.bus` only."""
