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
