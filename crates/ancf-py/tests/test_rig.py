"""ancf.Rig against the board model on the wall clock (Rig.mock): round trips, the Rust
heartbeat keeping the watchdog fed while Python sleeps, host-side limits, the context
manager, and a board that stops answering raising RigError within the stated time."""

import threading
import time

import numpy as np
import pytest

import ancf

# Scheduling slack on a loaded machine, s (the bound itself is 0.725 s by default).
SLACK = 0.15


def limited_robot(kpa1):
    d = ancf.Robot.paper().to_dict()
    d["section"][0]["max_pressure_kpa"] = kpa1
    return ancf.Robot.from_dict(d)


def test_info_and_round_trips():
    with ancf.Rig.mock() as rig:
        info = rig.info
        assert info.sections == 2
        assert info.firmware.count(".") == 2
        assert info.max_kpa == 200.0
        assert info.watchdog_ms == 500
        assert info.link == "simulated device"
        np.testing.assert_array_equal(info.limits_kpa, [200.0, 200.0])
        assert rig.heartbeat_period_s == pytest.approx(0.125)
        assert rig.detection_bound_s == pytest.approx(0.725)
        accepted = rig.set_pressures([120.0, -80.04])
        assert accepted.dtype == np.float64
        np.testing.assert_array_equal(accepted, [120.0, -80.0])
        st = rig.status()
        assert isinstance(st, ancf.RigStatus)
        assert st.targets_kpa.dtype == np.float64 and st.targets_kpa.shape == (2,)
        np.testing.assert_array_equal(st.targets_kpa, [120.0, -80.0])
        assert st.armed is True and st.vented is False
        assert st.watchdog_trips == 0 and st.faults == []
        time.sleep(0.4)  # the chamber-switching sequence
        np.testing.assert_array_equal(rig.status().outputs_kpa, [120.0, 80.0])
        rig.vent()
        st = rig.status()
        assert st.vented and st.armed
        np.testing.assert_array_equal(st.targets_kpa, [0.0, 0.0])
        assert "armed=True" in repr(st)


def test_the_watchdog_never_trips_while_python_sleeps():
    with ancf.Rig.mock() as rig:
        rig.set_pressures([100.0, -50.0])
        for _ in range(2):
            time.sleep(2)
            st = rig.status()
            assert st.armed, "the board's watchdog tripped"
            assert st.watchdog_trips == 0
            np.testing.assert_array_equal(st.targets_kpa, [100.0, -50.0])
        # Busy Python holding the GIL does not starve the heartbeat either.
        t = time.monotonic()
        while time.monotonic() < t + 1.0:
            pass
        st = rig.status()
        assert st.armed and st.watchdog_trips == 0


def test_limits_are_refused_on_the_host():
    robot = limited_robot(100.0)
    with ancf.Rig.mock(robot=robot) as rig:
        np.testing.assert_array_equal(rig.info.limits_kpa, [100.0, 200.0])
        with pytest.raises(ValueError, match="nothing was sent"):
            rig.set_pressures([150.0, 0.0])
        with pytest.raises(ValueError):
            rig.set_pressures([0.0, -200.5])
        with pytest.raises(ValueError):
            rig.set_pressures([float("nan"), 0.0])
        with pytest.raises(ValueError):
            rig.set_pressures([10.0])
        assert not rig.failed
        assert rig.status().vented, "a refused set reached the board"
        rig.set_pressures([100.0, -200.0])
        np.testing.assert_array_equal(rig.status().targets_kpa, [100.0, -200.0])


def test_the_board_limit_applies_with_the_builtin_robot():
    with ancf.Rig.mock() as rig:
        with pytest.raises(ValueError, match="200"):
            rig.set_pressures([200.1, 0.0])


def test_context_manager_and_close_vent_and_end_the_session():
    with pytest.raises(KeyError):
        with ancf.Rig.mock() as rig:
            rig.set_pressures([150.0, 150.0])
            raise KeyError("the block failed")
    with pytest.raises(ancf.RigError, match="closed"):
        rig.status()
    rig = ancf.Rig.mock()
    rig.set_pressures([50.0, 0.0])
    rig.close()
    rig.close()  # twice is fine
    with pytest.raises(ancf.RigError, match="closed"):
        rig.set_pressures([0.0, 0.0])


def test_rig_error_is_an_ancf_error():
    assert issubclass(ancf.RigError, ancf.AncfError)
    assert issubclass(ancf.RigError, RuntimeError)


@pytest.mark.parametrize("fault", ["hang-at=2", "mute-at=2", "cut-at=2"])
def test_a_dead_board_is_detected_within_the_bound_without_a_call(fault):
    # Write 1 is the handshake, write 2 the first heartbeat (125 ms later): the board dies
    # there, while Python makes no call.
    t0 = time.monotonic()
    rig = ancf.Rig.mock(faults=fault)
    while not rig.failed and time.monotonic() < t0 + 3:
        time.sleep(0.002)
    took = time.monotonic() - t0
    assert rig.failed
    assert took <= rig.detection_bound_s + SLACK, (fault, took)
    print(f"{fault}: detected after {took * 1e3:.0f} ms")
    t = time.monotonic()
    with pytest.raises(ancf.RigError, match="has failed"):
        rig.status()
    with pytest.raises(ancf.RigError):
        rig.set_pressures([0.0, 0.0])
    assert time.monotonic() - t < 0.05, "a failed rig raises at once"
    with pytest.raises(ancf.RigError):
        rig.close()


def test_a_call_under_way_raises_within_the_attempts_and_releases_the_gil():
    rig = ancf.Rig.mock(faults="mute-at=2")  # the SET below is write 2: its reply is lost
    ticks = []
    done = threading.Event()

    def count():
        while not done.is_set():
            ticks.append(1)
            time.sleep(0.01)

    other = threading.Thread(target=count)
    other.start()
    t0 = time.monotonic()
    try:
        with pytest.raises(ancf.RigError, match="did not answer"):
            rig.set_pressures([100.0, 0.0])
    finally:
        took = time.monotonic() - t0
        done.set()
        other.join()
    assert took <= 0.6 + SLACK, took
    # The GIL was released during the 0.6 s of retries: the other thread ran.
    assert len(ticks) >= 20, len(ticks)
    assert rig.failed


def test_bad_arguments():
    with pytest.raises(ValueError, match="unknown fault"):
        ancf.Rig.mock(faults="melt=1")
    with pytest.raises(TypeError, match="ancf.Robot"):
        ancf.Rig.mock(robot="paper")
    with pytest.raises(ValueError, match="watchdog_ms"):
        ancf.Rig.open("/dev/null", watchdog_ms=10)
    with pytest.raises(ValueError, match="reply_timeout_ms"):
        ancf.Rig.open("/dev/null", reply_timeout_ms=5)
    with pytest.raises(ValueError, match="boot_wait_ms"):
        ancf.Rig.open("/dev/null", boot_wait_ms=70_000)
    # A negative count is bad input like any other (it was pyo3's OverflowError).
    with pytest.raises(ValueError, match="boot_wait_ms"):
        ancf.Rig.open("/dev/null", boot_wait_ms=-1)
    with pytest.raises(ancf.RigError, match="cannot open"):
        ancf.Rig.open("/nonexistent/tty")


# The child for the Ctrl-C tests: a script with a Rig open and pressures set, either asleep
# or in a loop of set_pressures calls (so that the SIGINT can land inside the Rust call).
# After the with block has handled the KeyboardInterrupt (vented and closed), the `finally`
# reads the simulated board itself, not over the link, and prints what it holds.
CTRL_C_CHILD = """
import sys, time
import ancf
mode = sys.argv[1]
rig = ancf.Rig.mock()
try:
    with rig:
        rig.set_pressures([150.0, -120.0])
        time.sleep(0.4)  # past the chamber-switching sequence: the regulators are pressurised
        st = rig.mock_board_status()
        print("ready", *st.targets_kpa, *st.outputs_kpa, flush=True)
        i = 0
        while True:
            if mode == "sleep":
                time.sleep(60)
            else:
                i += 1
                rig.set_pressures([100.0 + i % 50, -120.0])
                time.sleep(0.002)
finally:
    st = rig.mock_board_status()
    print("board", *st.targets_kpa, *st.outputs_kpa, st.watchdog_trips, flush=True)
"""


@pytest.mark.parametrize("mode", ["sleep", "calls"])
def test_ctrl_c_vents_the_board_and_ends_as_a_keyboard_interrupt(mode):
    import os
    import signal
    import subprocess
    import sys

    child = subprocess.Popen(
        [sys.executable, "-c", CTRL_C_CHILD, mode],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        ready = child.stdout.readline().split()
        assert ready and ready[0] == "ready", (ready, child.stderr.read() if not ready else "")
        # The board was pressurised: targets 150/-120, both regulators at their setpoints.
        assert [float(v) for v in ready[1:]][:2] == [150.0, -120.0]
        assert [float(v) for v in ready[1:]][2:] == [150.0, 120.0]
        time.sleep(0.3)  # inside the sleep or the loop of calls
        t0 = time.monotonic()
        child.send_signal(signal.SIGINT)
        out, err = child.communicate(timeout=10)
        took = time.monotonic() - t0
    finally:
        if child.poll() is None:
            child.kill()
    board = out.split()
    assert board and board[0] == "board", (out, err)
    targets, outputs, trips = board[1:3], board[3:5], board[5]
    # Vented by the host (the with block), not by the board's watchdog: every target and
    # regulator setpoint zero on the board itself, no watchdog trip.
    assert [float(v) for v in targets] == [0.0, 0.0], (out, err)
    assert [float(v) for v in outputs] == [0.0, 0.0], (out, err)
    assert trips == "0"
    # KeyboardInterrupt semantics: the traceback, and the process ends by SIGINT (as Python
    # does for an uncaught KeyboardInterrupt), promptly.
    assert "KeyboardInterrupt" in err, err
    assert child.returncode == -signal.SIGINT, (child.returncode, err)
    assert took < 2.0, took


def test_mock_board_status_is_for_the_mock_only():
    rig = ancf.Rig.mock()
    rig.set_pressures([10.0, 0.0])
    np.testing.assert_array_equal(rig.mock_board_status().targets_kpa, [10.0, 0.0])
    rig.close()
    assert rig.mock_board_status().vented  # read on the board, after close
