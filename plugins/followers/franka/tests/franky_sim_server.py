"""Run a franky-sim robot server (the real FCI wire protocol over TCP/UDP) on 127.0.0.1 for the tests.

It runs in its own process because pylibfranka's blocking calls hold the GIL: a server thread in the test
process would never get to answer. Prints ``READY`` once it accepts connections.

Fault options emulate what a real robot reports, on the same protocol:
  --library-version N   behave like a robot whose firmware speaks protocol version N: a client speaking another
                        version gets the handshake status "incompatible library version" (a version mismatch)
  --robot-mode MODE     report this robot mode while idle (``other``: brakes locked / not in FCI mode;
                        ``user_stopped``: the external activation device is pressed)
"""

from __future__ import annotations

import argparse
import logging
import sys


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--library-version", type=int, default=None)
    parser.add_argument("--robot-mode", choices=["normal", "other", "user_stopped"], default="normal")
    args = parser.parse_args()
    logging.basicConfig(level=logging.WARNING)
    logging.getLogger("numba").setLevel(logging.WARNING)

    import franky_sim
    from franky_sim import franka_robot_server
    from franky_sim.franka_robot_protocol import RobotMode
    from franky_sim.mujoco_simulator import MujocoSimulator

    if args.library_version is not None:
        _refuse_other_versions(args.library_version)
    if args.robot_mode != "normal":
        mode = {"other": RobotMode.kOther, "user_stopped": RobotMode.kUserStopped}[args.robot_mode]
        base = franka_robot_server.FrankaRobotServer.robot_state

        def robot_state(self):
            return base.fget(self).replace(robot_mode=mode)

        franka_robot_server.FrankaRobotServer.robot_state = property(robot_state)

    with MujocoSimulator(enable_visualization=False) as sim:
        sim.add_robot()
        with franky_sim.SimulationServer(sim, hostname_candidates=["127.0.0.1"]) as server:
            print("READY", flush=True)
            try:
                server.run_forever()
            except KeyboardInterrupt:
                pass


def _refuse_other_versions(server_version: int) -> None:
    """The robot's side of the handshake: status kIncompatibleLibraryVersion plus the robot's own version."""
    import struct

    from franky_sim import franka_server
    from franky_sim.franka_server import ConnectCommand, ConnectStatus, MessageHeader

    accept = ConnectCommand.handle

    def handle(self, server, command_type_struct: str = "I"):
        if self.version == server_version:
            return accept(self, server, command_type_struct=command_type_struct)
        header = MessageHeader(self.command_type, self.command_id, 8).to_bytes(command_type_struct=command_type_struct)
        # libfranka reads a packed {uint8 status; uint16 version}: franky-sim never needed the version field.
        body = struct.pack("<BH5x", ConnectStatus.kIncompatibleLibraryVersion.value, server_version)
        self.client_socket.sendall(header + body)

    franka_server.ConnectCommand.handle = handle


if __name__ == "__main__":
    sys.exit(main())
