"""libfranka's failures become DeviceError messages that name the problem and the fix."""

from factr_franka import errors


class NetworkException(RuntimeError):
    pass


class ControlException(RuntimeError):
    pass


class RealtimeException(RuntimeError):
    pass


IP = "127.0.0.1"


def test_version_mismatch_names_both_versions():
    exc = RuntimeError("libfranka: Incompatible library version (server version: 9, library version: 10). Please")
    category, text = errors.describe(exc, IP)
    assert category == errors.VERSION_MISMATCH
    assert "protocol 9" in text and "speaks 10" in text and "pylibfranka" in text


def test_refused_connection_means_fci_is_off():
    exc = NetworkException("libfranka: Connection to FCI refused. Please install FCI feature or enable FCI mode")
    category, text = errors.describe(exc, IP)
    assert category == errors.FCI_DISABLED and "activate FCI" in text


def test_timeout_means_unreachable():
    category, text = errors.describe(NetworkException("libfranka: Connection timeout"), IP)
    assert category == errors.UNREACHABLE and f"ping {IP}" in text


def test_lost_udp_stream_is_connection_lost():
    category, text = errors.describe(NetworkException("libfranka: UDP receive: Resource temporarily"), IP)
    assert category == errors.CONNECTION_LOST


def test_reflex_mentions_recovery_and_thresholds():
    category, text = errors.describe(ControlException("libfranka: Move command aborted: motion aborted by "
                                                      "reflex! [\"cartesian_reflex\"]"), IP)
    assert category == errors.REFLEX and "auto_recover" in text and "upper_torque" in text


def test_realtime_kernel_missing():
    category, text = errors.describe(RealtimeException("libfranka: Running kernel does not have realtime"), IP)
    assert category == errors.REALTIME and "realtime: ignore" in text


def test_robot_modes():
    assert errors.mode_problem("RobotMode.Other")[0] == errors.BRAKES_LOCKED
    assert "unlock" in errors.mode_problem("Other")[1]
    assert errors.mode_problem("RobotMode.UserStopped")[0] == errors.USER_STOPPED
    assert errors.mode_problem("RobotMode.Idle") is None
    assert errors.mode_problem("RobotMode.Move") is None


def test_missing_pylibfranka_says_what_to_install():
    category, text = errors.describe(ModuleNotFoundError("No module named 'pylibfranka'"), IP)
    assert "pip install pylibfranka==0.21.3" in text
