"""Shared by the franky-sim tests (importable because conftest.py puts this folder on sys.path)."""

from factr_franka.follower import FrankaFollower

HOST = "127.0.0.1"  # loopback only: the tests never talk to any other address

# Stiffer wrist gains than the defaults so the slower-than-real-time simulation on a loaded CI machine still
# settles within the conformance test's second.
TEST_GAINS = dict(stiffness=[600, 600, 600, 600, 250, 200, 100], damping=[50, 50, 50, 50, 30, 25, 15])


def make_follower(**overrides) -> FrankaFollower:
    fields = dict(robot_ip=HOST, realtime="ignore", watchdog_s=2.0, connect_timeout_s=5.0, **TEST_GAINS)
    fields.update(overrides)
    return FrankaFollower(FrankaFollower.Config(**fields))


def wait_robot_time(arm, seconds: float, timeout_s: float = 30.0) -> None:
    """Block until the arm's control loop has run `seconds` of robot time (one tick = 1 ms)."""
    import time

    target = arm.control_ticks + round(seconds / 0.001)
    deadline = time.monotonic() + timeout_s
    while arm.control_ticks < target:
        if time.monotonic() > deadline:
            raise TimeoutError(f"the control loop ran only {arm.control_ticks} of {target} ticks")
        arm.read()  # surfaces a fault instead of waiting for nothing
        time.sleep(0.005)


def franka_helper_processes() -> list[int]:
    """PIDs of live factr_franka helper processes (control loop, hand) started by this test process."""
    import os

    me, found = os.getpid(), []
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat") as f:
                fields = f.read().rsplit(")", 1)[1].split()
            with open(f"/proc/{entry}/cmdline", "rb") as f:
                cmdline = f.read()
        except OSError:
            continue
        state, ppid = fields[0], int(fields[1])
        if ppid == me and state != "Z" and b"factr_franka." in cmdline:
            found.append(int(entry))
    return found
